# Programs: vcore-sim (installed).
find_package(CLI11 REQUIRED)
find_package(Git QUIET)
# The version names the commit built from: generated at every build (not
# at configure time, which a later commit in the same build tree would
# leave behind in --version and results.json).
set(_vcore_version_header "${CMAKE_CURRENT_BINARY_DIR}/generated/vcore_version.hpp")
add_custom_target(vcore_version_header
  COMMAND ${CMAKE_COMMAND} "-DSOURCE_DIR=${PROJECT_SOURCE_DIR}" "-DOUT=${_vcore_version_header}"
          "-DBASE_VERSION=${PROJECT_VERSION}" "-DGIT=${GIT_EXECUTABLE}"
          -P "${PROJECT_SOURCE_DIR}/cmake/VcoreVersion.cmake"
  BYPRODUCTS "${_vcore_version_header}"
  COMMENT "vcore-sim: version from git describe"
  VERBATIM)

add_executable(vcore-sim vcore_sim.cpp replay.cpp)
target_link_libraries(vcore-sim PRIVATE vcore::sim CLI11::CLI11 nlohmann_json::nlohmann_json vcore_warnings)
# The plotting step and the replay page template live beside the program,
# found relative to the executable: <bindir>/../share/vcore/ once installed,
# and the same relative place in the build tree (copied there at build
# time). No absolute path of the source or build tree is compiled in.
file(RELATIVE_PATH VCORE_PLOT_RELDIR "/_/${CMAKE_INSTALL_BINDIR}" "/_/${CMAKE_INSTALL_DATADIR}/vcore")
set(_vcore_share_files plot_results.py replay.html)
set(_vcore_share_build "")
foreach(f ${_vcore_share_files})
  set(_dst "${CMAKE_CURRENT_BINARY_DIR}/${VCORE_PLOT_RELDIR}/${f}")
  add_custom_command(OUTPUT "${_dst}"
    COMMAND ${CMAKE_COMMAND} -E copy "${PROJECT_SOURCE_DIR}/scripts/${f}" "${_dst}"
    DEPENDS "${PROJECT_SOURCE_DIR}/scripts/${f}"
    COMMENT "vcore-sim: ${f} beside the program")
  list(APPEND _vcore_share_build "${_dst}")
endforeach()
add_custom_target(vcore_plot_script ALL DEPENDS ${_vcore_share_build})
add_dependencies(vcore-sim vcore_plot_script vcore_version_header)
target_include_directories(vcore-sim PRIVATE "${CMAKE_CURRENT_BINARY_DIR}/generated")
target_compile_definitions(vcore-sim PRIVATE
  VCORE_PLOT_RELPATH="${VCORE_PLOT_RELDIR}/plot_results.py"
  VCORE_REPLAY_RELPATH="${VCORE_PLOT_RELDIR}/replay.html")
install(TARGETS vcore-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${PROJECT_SOURCE_DIR}/scripts/plot_results.py ${PROJECT_SOURCE_DIR}/scripts/replay.html
        DESTINATION ${CMAKE_INSTALL_DATADIR}/vcore)

# One drone per process over Cyclone DDS: vcore-node, and
# `vcore-sim run --transport dds` (launcher + monitor in apps/dds_run.cpp).
# The top level adds src/dds after apps/, so test the same condition it does
# (vcore::dds is linked by name; CMake resolves it at generate time).
if(VCORE_BUILD_DDS)
  find_package(CycloneDDS QUIET)
endif()
if(VCORE_BUILD_DDS AND CycloneDDS_FOUND)
  find_package(nlohmann_json REQUIRED)
  add_executable(vcore-node vcore_node.cpp)
  target_link_libraries(vcore-node PRIVATE vcore::sim vcore::dds CLI11::CLI11 nlohmann_json::nlohmann_json vcore_warnings)
  install(TARGETS vcore-node RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  target_sources(vcore-sim PRIVATE dds_run.cpp)
  target_link_libraries(vcore-sim PRIVATE vcore::dds nlohmann_json::nlohmann_json)
  target_compile_definitions(vcore-sim PRIVATE VCORE_HAVE_DDS=1)
  add_dependencies(vcore-sim vcore-node)
endif()
