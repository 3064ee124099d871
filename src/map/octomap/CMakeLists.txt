# vcore::octomap: the OccupancyMap adapter over octomap::OcTree. Only this
# target sees OctoMap headers; the core stays free of them.
add_library(vcore_octomap octomap_map.cpp)
add_library(vcore::octomap ALIAS vcore_octomap)
set_target_properties(vcore_octomap PROPERTIES EXPORT_NAME octomap OUTPUT_NAME vcore_octomap
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
# Debian's octomap-config.cmake defines the imported targets `octomap` (which
# links `octomath`) besides OCTOMAP_INCLUDE_DIRS / OCTOMAP_LIBRARIES. Linking
# the imported target keeps absolute paths out of the installed export set;
# vcoreConfig.cmake re-finds octomap before loading our targets.
if(TARGET octomap)
  target_link_libraries(vcore_octomap PUBLIC vcore::vcore octomap)
else()
  target_include_directories(vcore_octomap SYSTEM PUBLIC ${OCTOMAP_INCLUDE_DIRS})
  target_link_libraries(vcore_octomap PUBLIC vcore::vcore ${OCTOMAP_LIBRARIES})
endif()
target_link_libraries(vcore_octomap PRIVATE $<BUILD_INTERFACE:vcore_warnings>)
