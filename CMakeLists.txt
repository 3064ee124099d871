cmake_minimum_required(VERSION 3.22)
project(vcore VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Virtual-core formation flight and large-obstacle avoidance for drone swarms")

# ---------------------------------------------------------------------------
# Options. Tests, examples, benchmarks, the simulator and the warning set
# default to ON only when vcore is the top-level project; a project that
# adds vcore with add_subdirectory/FetchContent gets the libraries only.
# Optional parts are found QUIET: a part whose dependency is missing is left
# out with a status line (the summary at the end says what was built), so
# the core configures and builds without OctoMap, FCL, Cyclone DDS, GTest or
# Google Benchmark and without any option. VCORE_REQUIRE_OPTIONAL=ON turns
# a missing dependency of a part that is switched on into an error (the
# project's own scripts/build.sh does, so CI never skips a part silently).
# ---------------------------------------------------------------------------
option(VCORE_BUILD_TESTS "Build the ctest suites (needs GTest)" ${PROJECT_IS_TOP_LEVEL})
option(VCORE_BUILD_EXAMPLES "Build the numbered examples and run them in ctest" ${PROJECT_IS_TOP_LEVEL})
option(VCORE_BUILD_BENCHMARKS "Build the Google Benchmark programs (when benchmark is found)" ${PROJECT_IS_TOP_LEVEL})
option(VCORE_BUILD_OCTOMAP "Build vcore::octomap, the OctoMap map adapter (when OctoMap is found)" ON)
option(VCORE_BUILD_SIM "Build vcore::sim and vcore-sim (when FCL, yaml-cpp, nlohmann-json, CLI11 are found)"
       ${PROJECT_IS_TOP_LEVEL})
option(VCORE_BUILD_DDS "Build vcore::dds (when Cyclone DDS is found; needs the simulator for its programs)"
       ${PROJECT_IS_TOP_LEVEL})
option(VCORE_WARNINGS "Compile vcore's own targets with -Wall -Wextra -Wpedantic -Wshadow ..." ${PROJECT_IS_TOP_LEVEL})
option(VCORE_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
option(VCORE_REQUIRE_OPTIONAL "Fail when a dependency of a part switched on above is missing" OFF)

# vcore_optional(<part> <found> <why>): a part switched on whose dependency
# is missing is dropped with a status line, or fails under VCORE_REQUIRE_OPTIONAL.
set(VCORE_SKIPPED "")
function(vcore_optional part found why)
  if(found)
    return()
  endif()
  if(VCORE_REQUIRE_OPTIONAL)
    message(FATAL_ERROR "vcore: ${part} is switched on but ${why} (VCORE_REQUIRE_OPTIONAL is ON)")
  endif()
  message(STATUS "vcore: ${part} not built: ${why}")
  set(VCORE_SKIPPED "${VCORE_SKIPPED};${part} (${why})" PARENT_SCOPE)
endfunction()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
# VCORE_SANITIZE, VCORE_BUILD_FUZZERS: instrumentation of every target below.
include(VcoreSanitize)

# C++17 for everything public; a target may ask for more privately.
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# Warnings live on a helper target, never in global flags.
# (Off by default in a parent project: its own flags decide.)
add_library(vcore_warnings INTERFACE)
if(VCORE_WARNINGS)
  target_compile_options(vcore_warnings INTERFACE
    $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
      $<$<BOOL:${VCORE_WARNINGS_AS_ERRORS}>:-Werror>>)
endif()

# ---------------------------------------------------------------------------
# Dependencies of the core
# ---------------------------------------------------------------------------
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(NLopt REQUIRED)
find_package(LibLBFGS REQUIRED)   # cmake/FindLibLBFGS.cmake (Debian liblbfgs-dev)
find_package(CHOLMOD)             # cmake/FindCHOLMOD.cmake (SuiteSparse); optional fit backend

# ---------------------------------------------------------------------------
# The core library vcore::vcore
# ---------------------------------------------------------------------------
add_library(vcore)
add_library(vcore::vcore ALIAS vcore)
set_target_properties(vcore PROPERTIES EXPORT_NAME vcore OUTPUT_NAME vcore
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
target_compile_features(vcore PUBLIC cxx_std_17)
target_include_directories(vcore PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(vcore PUBLIC Eigen3::Eigen PRIVATE NLopt::nlopt LibLBFGS::LibLBFGS
  $<BUILD_INTERFACE:vcore_warnings>)

if(CHOLMOD_FOUND)
  target_link_libraries(vcore PRIVATE CHOLMOD::CHOLMOD)
  target_compile_definitions(vcore PRIVATE VCORE_HAVE_CHOLMOD=1)
endif()

# One folder per module; each src/<module>/CMakeLists.txt adds its sources.
foreach(module core spline map opt formation obstacle search assign comm agent)
  add_subdirectory(src/${module})
endforeach()

# Optional parts, each found QUIET (vcore_optional above).
set(VCORE_COMPONENTS "")   # installed components: find_package(vcore COMPONENTS ...)

if(VCORE_BUILD_OCTOMAP)
  find_package(octomap QUIET)
  vcore_optional(vcore::octomap "${octomap_FOUND}" "OctoMap not found (Debian: liboctomap-dev)")
  if(octomap_FOUND)
    add_subdirectory(src/map/octomap)
    list(APPEND VCORE_COMPONENTS octomap)
  endif()
endif()

if(VCORE_BUILD_SIM)
  find_package(fcl QUIET)
  find_package(yaml-cpp QUIET)
  find_package(nlohmann_json 3 QUIET)
  find_package(CLI11 QUIET)
  set(_vcore_sim_missing "")
  foreach(_dep fcl yaml-cpp nlohmann_json CLI11)
    if(NOT ${_dep}_FOUND)
      list(APPEND _vcore_sim_missing ${_dep})
    endif()
  endforeach()
  string(REPLACE ";" ", " _vcore_sim_why "${_vcore_sim_missing}")
  if(_vcore_sim_missing)
    vcore_optional("vcore::sim and vcore-sim" FALSE
      "${_vcore_sim_why} not found (Debian: libfcl-dev libyaml-cpp-dev nlohmann-json3-dev libcli11-dev)")
  else()
    add_subdirectory(src/sim)
    add_subdirectory(apps)
    list(APPEND VCORE_COMPONENTS sim)
  endif()
endif()

if(VCORE_BUILD_DDS)
  find_package(CycloneDDS QUIET)
  if(NOT CycloneDDS_FOUND)
    vcore_optional(vcore::dds FALSE "Cyclone DDS not found (Debian: cyclonedds-dev cyclonedds-tools)")
  elseif(NOT TARGET vcore::sim)
    vcore_optional(vcore::dds FALSE "the simulator (VCORE_BUILD_SIM) is not built")
  else()
    add_subdirectory(src/dds)
    list(APPEND VCORE_COMPONENTS dds)
  endif()
endif()

# ---------------------------------------------------------------------------
# Install: one export set per component, headers only of the parts built.
# ---------------------------------------------------------------------------
set(VCORE_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/vcore)
install(TARGETS vcore EXPORT vcoreTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT vcoreTargets NAMESPACE vcore:: DESTINATION ${VCORE_CMAKE_DIR})
install(DIRECTORY include/vcore DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  PATTERN "sim" EXCLUDE
  PATTERN "dds" EXCLUDE
  PATTERN "octomap_map.hpp" EXCLUDE)
set(_vcore_component_target_octomap vcore_octomap)
set(_vcore_component_target_sim vcore_sim)
set(_vcore_component_target_dds vcore_dds)
foreach(c ${VCORE_COMPONENTS})
  string(SUBSTRING ${c} 0 1 _first)
  string(TOUPPER ${_first} _first)
  string(SUBSTRING ${c} 1 -1 _rest)
  set(_set vcore${_first}${_rest}Targets)   # vcoreOctomapTargets, vcoreSimTargets, vcoreDdsTargets
  install(TARGETS ${_vcore_component_target_${c}} EXPORT ${_set}
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT ${_set} NAMESPACE vcore:: DESTINATION ${VCORE_CMAKE_DIR})
endforeach()
if(TARGET vcore_octomap)
  install(FILES include/vcore/map/octomap_map.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vcore/map)
endif()
if(TARGET vcore_sim)
  install(DIRECTORY include/vcore/sim DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vcore)
endif()
if(TARGET vcore_dds)
  install(DIRECTORY include/vcore/dds DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vcore)
endif()
install(FILES cmake/FindLibLBFGS.cmake cmake/FindCHOLMOD.cmake DESTINATION ${VCORE_CMAKE_DIR})
string(REPLACE ";" " " VCORE_COMPONENTS_LIST "${VCORE_COMPONENTS}")
set(VCORE_COMPONENTS_TEXT "${VCORE_COMPONENTS_LIST}")
if(VCORE_COMPONENTS_TEXT STREQUAL "")
  set(VCORE_COMPONENTS_TEXT "none")
endif()
configure_package_config_file(cmake/vcoreConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/vcoreConfig.cmake
  INSTALL_DESTINATION ${VCORE_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/vcoreConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/vcoreConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/vcoreConfigVersion.cmake
        DESTINATION ${VCORE_CMAKE_DIR})

# `cpack -G DEB` in the build folder: one Debian package with everything
# built (cmake/VcorePackaging.cmake).
include(VcorePackaging)

# ---------------------------------------------------------------------------
# Tests, examples, benchmarks
# ---------------------------------------------------------------------------
if(VCORE_BUILD_TESTS)
  find_package(GTest QUIET)
  vcore_optional("tests" "${GTest_FOUND}" "GTest not found (Debian: libgtest-dev libgmock-dev)")
  if(GTest_FOUND)
    enable_testing()
    include(GoogleTest)
    add_subdirectory(tests)
  endif()
endif()
if(VCORE_BUILD_EXAMPLES)
  enable_testing()
  add_subdirectory(examples)
endif()
if(VCORE_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  vcore_optional("benchmarks" "${benchmark_FOUND}" "Google Benchmark not found (Debian: libbenchmark-dev)")
  if(benchmark_FOUND)
    add_subdirectory(benchmarks)
  endif()
endif()
if(VCORE_BUILD_FUZZERS)
  if(NOT TARGET vcore::sim)
    message(FATAL_ERROR "VCORE_BUILD_FUZZERS needs vcore::sim (fuzz_scenario parses scenarios)")
  endif()
  enable_testing()
  add_subdirectory(fuzz)
endif()

# What was built, in one line (and what was left out, and why).
set(_vcore_built "vcore::vcore")
foreach(c ${VCORE_COMPONENTS})
  list(APPEND _vcore_built vcore::${c})
endforeach()
foreach(t vcore-sim vcore-node)
  if(TARGET ${t})
    list(APPEND _vcore_built ${t})
  endif()
endforeach()
if(TARGET GTest::gtest AND VCORE_BUILD_TESTS)
  list(APPEND _vcore_built tests)
endif()
if(VCORE_BUILD_EXAMPLES)
  list(APPEND _vcore_built examples)
endif()
if(TARGET benchmark::benchmark AND VCORE_BUILD_BENCHMARKS)
  list(APPEND _vcore_built benchmarks)
endif()
string(REPLACE ";" ", " _vcore_built "${_vcore_built}")
list(FILTER VCORE_SKIPPED EXCLUDE REGEX "^$")
string(REPLACE ";" "; " _vcore_skipped "${VCORE_SKIPPED}")
if(_vcore_skipped STREQUAL "")
  set(_vcore_skipped "nothing")
endif()
message(STATUS "vcore ${PROJECT_VERSION}: building ${_vcore_built}; left out: ${_vcore_skipped}")
