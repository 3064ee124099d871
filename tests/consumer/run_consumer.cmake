# ctest driver: install the build tree into a fresh prefix, build the consumer
# project against it, run it; run the installed vcore-sim (when built) with
# --out and check its figures, then again from a copy of the prefix in
# another folder (nothing may point back at the source or build tree).
# Checks too that find_package(vcore COMPONENTS <installed ones>) loads them
# and builds example 03 against them, that an unknown component fails with
# its reason, and that the installed vcore-sim writes replay.html.
# Arguments: -DBUILD_DIR -DSOURCE_DIR -DPROJECT_DIR -DWORK_DIR -DGENERATOR
cmake_minimum_required(VERSION 3.22)  # policies of -P scripts (IN_LIST)
file(REMOVE_RECURSE "${WORK_DIR}")
execute_process(COMMAND ${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${WORK_DIR}/prefix"
                RESULT_VARIABLE r OUTPUT_QUIET)
if(r)
  message(FATAL_ERROR "install failed: ${r}")
endif()
# Ask for every component that was installed (COMPONENTS: each must load)
# and build example 03 against the package when vcore::sim is there.
file(GLOB _sets RELATIVE "${WORK_DIR}/prefix/lib/cmake/vcore" "${WORK_DIR}/prefix/lib/cmake/vcore/vcore*Targets.cmake")
set(components "")
foreach(f ${_sets})
  if(f MATCHES "^vcore(Octomap|Sim|Dds)Targets.cmake$")
    string(TOLOWER "${CMAKE_MATCH_1}" c)
    list(APPEND components ${c})
  endif()
endforeach()
message(STATUS "installed components: ${components}")
execute_process(COMMAND ${CMAKE_COMMAND} -S "${SOURCE_DIR}" -B "${WORK_DIR}/build" -G "${GENERATOR}"
                        -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DCMAKE_BUILD_TYPE=Release
                        "-DVCORE_COMPONENTS=${components}" -DVCORE_EXAMPLES_DIR=${PROJECT_DIR}/examples
                RESULT_VARIABLE r)
if(r)
  message(FATAL_ERROR "consumer configure failed: ${r}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build "${WORK_DIR}/build" RESULT_VARIABLE r)
if(r)
  message(FATAL_ERROR "consumer build failed: ${r}")
endif()
execute_process(COMMAND "${WORK_DIR}/build/consumer" RESULT_VARIABLE r)
if(r)
  message(FATAL_ERROR "consumer run failed: ${r}")
endif()
if(EXISTS "${WORK_DIR}/build/consumer_octomap")
  execute_process(COMMAND "${WORK_DIR}/build/consumer_octomap" RESULT_VARIABLE r)
  if(r)
    message(FATAL_ERROR "consumer_octomap run failed: ${r}")
  endif()
endif()
if("sim" IN_LIST components)
  if(NOT EXISTS "${WORK_DIR}/build/formation")
    message(FATAL_ERROR "example 03 was not built against the installed vcore::sim")
  endif()
  execute_process(COMMAND "${WORK_DIR}/build/formation" RESULT_VARIABLE r OUTPUT_VARIABLE out)
  if(r)
    message(FATAL_ERROR "example 03 built against the package failed: ${r}\n${out}")
  endif()
  message(STATUS "example 03 against the installed package: ${out}")
endif()
# A component that does not exist: find_package fails and says why.
execute_process(COMMAND ${CMAKE_COMMAND} -S "${SOURCE_DIR}" -B "${WORK_DIR}/build-bad" -G "${GENERATOR}"
                        -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DVCORE_COMPONENTS=nosuch
                RESULT_VARIABLE r OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT r OR NOT "${out}${err}" MATCHES "vcore component 'nosuch' is not available: there is no such component")
  message(FATAL_ERROR "find_package(vcore COMPONENTS nosuch) did not fail clearly (${r}):\n${out}\n${err}")
endif()

# The installed simulator writes results and figures, from its prefix and
# from a copy of that prefix elsewhere (source and build trees not consulted:
# VCORE_PLOT_SCRIPT is cleared).
set(ENV{VCORE_PLOT_SCRIPT} "")
# No installed program carries a path of the source or the build tree.
file(GLOB installed_programs "${WORK_DIR}/prefix/bin/*")
foreach(prog ${installed_programs})
  foreach(tree "${PROJECT_DIR}" "${BUILD_DIR}")
    file(STRINGS "${prog}" hits REGEX "${tree}/")
    if(hits)
      message(FATAL_ERROR "${prog} contains a path of ${tree}: ${hits}")
    endif()
  endforeach()
endforeach()
if(EXISTS "${WORK_DIR}/prefix/bin/vcore-sim")
  file(COPY "${WORK_DIR}/prefix/" DESTINATION "${WORK_DIR}/moved/elsewhere")
  foreach(prefix "${WORK_DIR}/prefix" "${WORK_DIR}/moved/elsewhere")
    set(out "${prefix}/../sim-out")
    file(REMOVE_RECURSE "${out}")
    execute_process(COMMAND "${prefix}/bin/vcore-sim" run "${SOURCE_DIR}/tiny.yaml" --out "${out}" --quiet
                    RESULT_VARIABLE r ERROR_VARIABLE err)
    if(r)
      message(FATAL_ERROR "installed vcore-sim (${prefix}) failed: ${r}\n${err}")
    endif()
    if(err MATCHES "plotting step")
      message(FATAL_ERROR "installed vcore-sim (${prefix}) did not plot:\n${err}")
    endif()
    foreach(f results.json topview.png edev.png speed.png replay.html)
      if(NOT EXISTS "${out}/${f}")
        message(FATAL_ERROR "installed vcore-sim (${prefix}) wrote no ${f}:\n${err}")
      endif()
      file(SIZE "${out}/${f}" sz)
      if(sz LESS 200)
        message(FATAL_ERROR "${out}/${f} is ${sz} bytes")
      endif()
    endforeach()
    file(READ "${out}/replay.html" page)
    if(page MATCHES "@VCORE_REPLAY_DATA@" OR NOT page MATCHES "\"trial_series\"")
      message(FATAL_ERROR "installed vcore-sim (${prefix}) wrote a replay.html without its data")
    endif()
    message(STATUS "installed vcore-sim in ${prefix}: results, figures and replay.html written")
  endforeach()
elseif(EXISTS "${BUILD_DIR}/apps/vcore-sim")
  message(FATAL_ERROR "vcore-sim was built but not installed into ${WORK_DIR}/prefix/bin")
endif()
