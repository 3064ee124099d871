# sources of module formation are added here: target_sources(vcore PRIVATE ...)
target_sources(vcore PRIVATE
  formation_template.cpp
  core_penalty.cpp
  laplacian_cost.cpp
  speed_allocation.cpp
  core_planner.cpp
  core_track.cpp)
