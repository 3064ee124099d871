# ctest driver: the committed tree is self-contained. Clones HEAD of the
# source checkout into an empty temporary folder (nothing beside it),
# checks that no tracked file points outside the repository, configures the
# clone, builds the programs that read data/ and runs them: a missing data
# file fails, and so does a skipped test.
# Arguments: -DSOURCE_DIR -DWORK_DIR -DGENERATOR [-DLAUNCHER]
find_package(Git REQUIRED)
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}/empty")
set(clone "${WORK_DIR}/empty/vcore")

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE r OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(r)
    message(FATAL_ERROR "${what} failed (${r}):\n${out}\n${err}")
  endif()
  set(last_out "${out}${err}" PARENT_SCOPE)
endfunction()

run("git clone" ${GIT_EXECUTABLE} clone --quiet --no-hardlinks "${SOURCE_DIR}" "${clone}")

# No tracked file refers to the project's machines' shared folder (the
# bracket spelling keeps this file from matching itself).
execute_process(COMMAND ${GIT_EXECUTABLE} grep -n -I -E "[.][.]/shar[e]d|/work/shar[e]d"
                WORKING_DIRECTORY "${clone}" RESULT_VARIABLE r OUTPUT_VARIABLE hits)
if(r EQUAL 0)
  message(FATAL_ERROR "tracked files refer to a folder outside the repository:\n${hits}")
endif()

set(cfg -S "${clone}" -B "${clone}/build" -G "${GENERATOR}" -DCMAKE_BUILD_TYPE=Release
        -DVCORE_BUILD_DDS=OFF)
if(LAUNCHER)
  # Paths relative to the clone so that a warm cache of the main build hits.
  set(ENV{CCACHE_BASEDIR} "${clone}")
  list(APPEND cfg -DCMAKE_CXX_COMPILER_LAUNCHER=${LAUNCHER})
endif()
run("configure the clone" ${CMAKE_COMMAND} ${cfg})

set(programs tests/map/test_octomap_map tests/opt/test_opt_geb079_flight)
run("build the clone's data readers" ${CMAKE_COMMAND} --build "${clone}/build" -j 2
    --target test_octomap_map test_opt_geb079_flight bench_map)
foreach(p ${programs})
  run("${p}" "${clone}/build/${p}")
  if(last_out MATCHES "SKIPPED")
    message(FATAL_ERROR "${p} skipped tests in the clone:\n${last_out}")
  endif()
  string(REGEX MATCH "[0-9]+ tests? from [0-9]+ test suites? ran" ran "${last_out}")
  message(STATUS "clone: ${p}: ${ran}, none skipped")
endforeach()
# The map benchmark loads the scan too (one short repetition).
run("bench_map on the scan" "${clone}/build/benchmarks/bench_map" --benchmark_filter=OctoMap
    --benchmark_min_time=0.01)
file(REMOVE_RECURSE "${WORK_DIR}")
