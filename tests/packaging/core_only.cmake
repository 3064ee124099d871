# ctest driver: a user without OctoMap, Google Benchmark, GTest, FCL or
# Cyclone DDS configures and builds vcore with no option. The configure
# summary names what was left out, the install holds no header or target
# of a part not built, a consumer asking for the missing component gets a
# clear error, one asking for nothing (or OPTIONAL_COMPONENTS) builds, and
# VCORE_REQUIRE_OPTIONAL=ON turns the missing dependency into an error.
# Arguments: -DSOURCE_DIR -DWORK_DIR -DGENERATOR [-DLAUNCHER]
cmake_minimum_required(VERSION 3.22)
file(REMOVE_RECURSE "${WORK_DIR}")
set(build "${WORK_DIR}/build")
set(prefix "${WORK_DIR}/prefix")
set(hide)
foreach(p octomap benchmark GTest fcl CycloneDDS)
  list(APPEND hide -DCMAKE_DISABLE_FIND_PACKAGE_${p}=ON)
endforeach()
set(cfg -S "${SOURCE_DIR}" -B "${build}" -G "${GENERATOR}" -DCMAKE_BUILD_TYPE=Release ${hide})
if(LAUNCHER)
  set(ENV{CCACHE_BASEDIR} "${SOURCE_DIR}")
  list(APPEND cfg -DCMAKE_CXX_COMPILER_LAUNCHER=${LAUNCHER})
endif()

include("${CMAKE_CURRENT_LIST_DIR}/run_step.cmake")

run("configure without the optional dependencies" ${CMAKE_COMMAND} ${cfg})
string(REGEX MATCH "vcore [0-9.]+: building [^\n]*" summary "${last_out}")
message(STATUS "${summary}")
foreach(part "vcore::octomap" "benchmarks" "tests" "vcore::sim" "vcore::dds")
  if(NOT summary MATCHES "left out:.*${part}")
    message(FATAL_ERROR "the configure summary does not name ${part} as left out:\n${summary}")
  endif()
endforeach()
if(NOT summary MATCHES "building vcore::vcore, examples;")
  message(FATAL_ERROR "expected the core and the examples to be built:\n${summary}")
endif()
run("build" ${CMAKE_COMMAND} --build "${build}" -j 2)
run("install" ${CMAKE_COMMAND} --install "${build}" --prefix "${prefix}")
foreach(f include/vcore/map/octomap_map.hpp include/vcore/sim include/vcore/dds
          lib/cmake/vcore/vcoreOctomapTargets.cmake lib/cmake/vcore/vcoreSimTargets.cmake bin/vcore-sim)
  if(EXISTS "${prefix}/${f}")
    message(FATAL_ERROR "${f} is installed although its part was not built")
  endif()
endforeach()
foreach(f include/vcore/agent/agent.hpp include/vcore/map/voxel_grid.hpp lib/cmake/vcore/vcoreConfig.cmake)
  if(NOT EXISTS "${prefix}/${f}")
    message(FATAL_ERROR "${f} is not installed")
  endif()
endforeach()

set(consumer "${SOURCE_DIR}/tests/consumer")
execute_process(COMMAND ${CMAKE_COMMAND} -S "${consumer}" -B "${WORK_DIR}/want-octomap" -G "${GENERATOR}"
                        -DCMAKE_PREFIX_PATH=${prefix} -DVCORE_COMPONENTS=octomap
                RESULT_VARIABLE r OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT r OR NOT "${out}${err}" MATCHES "vcore component 'octomap' is not available: this vcore was built without it")
  message(FATAL_ERROR "COMPONENTS octomap on a vcore without it did not fail clearly (${r}):\n${out}\n${err}")
endif()
message(STATUS "COMPONENTS octomap: fails with the reason")
run("consumer with OPTIONAL_COMPONENTS octomap" ${CMAKE_COMMAND} -S "${consumer}" -B "${WORK_DIR}/consumer" -G "${GENERATOR}"
    -DCMAKE_PREFIX_PATH=${prefix} -DVCORE_OPTIONAL_COMPONENTS=octomap)
if(NOT last_out MATCHES "vcore_octomap_FOUND=FALSE")
  message(FATAL_ERROR "vcore_octomap_FOUND is not FALSE:\n${last_out}")
endif()
run("consumer build" ${CMAKE_COMMAND} --build "${WORK_DIR}/consumer")
run("consumer run" "${WORK_DIR}/consumer/consumer")
message(STATUS "consumer of the core only: ${last_out}")

execute_process(COMMAND ${CMAKE_COMMAND} ${cfg} -DVCORE_REQUIRE_OPTIONAL=ON
                RESULT_VARIABLE r OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT r OR NOT "${out}${err}" MATCHES "vcore::octomap is switched on but OctoMap not found")
  message(FATAL_ERROR "VCORE_REQUIRE_OPTIONAL=ON without OctoMap did not fail clearly (${r}):\n${out}\n${err}")
endif()
message(STATUS "VCORE_REQUIRE_OPTIONAL=ON: fails naming OctoMap")
file(REMOVE_RECURSE "${WORK_DIR}")
