# sources of module opt are added here: target_sources(vcore PRIVATE ...)
target_sources(vcore PRIVATE cost_terms.cpp optimizer.cpp astar.cpp local_planner.cpp)
