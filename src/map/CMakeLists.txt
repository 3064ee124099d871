# sources of module map are added here: target_sources(vcore PRIVATE ...)
target_sources(vcore PRIVATE occupancy_map.cpp voxel_grid.cpp)
