target_sources(vcore PRIVATE agent.cpp conversions.cpp delivery.cpp fallbacks.cpp formation_keeping.cpp large_obstacles.cpp)
