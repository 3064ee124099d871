vcore_add_test(test_voxel_grid SOURCES test_voxel_grid.cpp)
if(TARGET vcore::octomap)
  vcore_add_test(test_octomap_map SOURCES test_octomap_map.cpp LIBS vcore::octomap)
endif()
