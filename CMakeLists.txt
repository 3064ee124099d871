cmake_minimum_required(VERSION 3.22)
project(vcore VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Virtual-core formation flight and large-obstacle avoidance for drone swarms")

# ---------------------------------------------------------------------------
# Options: everything optional defaults to "am I the top-level project".
# ---------------------------------------------------------------------------
if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  set(VCORE_TOP_LEVEL ON)
else()
  set(VCORE_TOP_LEVEL OFF)
endif()
option(VCORE_BUILD_TESTS "Build the ctest suites" ${VCORE_TOP_LEVEL})
option(VCORE_BUILD_EXAMPLES "Build the numbered examples" ${VCORE_TOP_LEVEL})
option(VCORE_BUILD_BENCHMARKS "Build the Google Benchmark programs" ${VCORE_TOP_LEVEL})
option(VCORE_BUILD_OCTOMAP "Build vcore::octomap (OctoMap map adapter)" ON)
option(VCORE_BUILD_SIM "Build vcore::sim and the vcore-sim program" ${VCORE_TOP_LEVEL})
option(VCORE_BUILD_DDS "Build vcore::dds when Cyclone DDS is found" ${VCORE_TOP_LEVEL})
option(VCORE_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
# VCORE_SANITIZE, VCORE_BUILD_FUZZERS: instrumentation of every target below.
include(VcoreSanitize)

# C++17 for everything public; a target may ask for more privately.
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# Warnings live on a helper target, never in global flags.
add_library(vcore_warnings INTERFACE)
target_compile_options(vcore_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
    $<$<BOOL:${VCORE_WARNINGS_AS_ERRORS}>:-Werror>>)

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

set(VCORE_EXPORT_TARGETS vcore)

if(VCORE_BUILD_OCTOMAP)
  find_package(octomap REQUIRED)
  add_subdirectory(src/map/octomap)
  list(APPEND VCORE_EXPORT_TARGETS vcore_octomap)
endif()

if(VCORE_BUILD_SIM)
  find_package(fcl REQUIRED)
  find_package(yaml-cpp REQUIRED)
  find_package(nlohmann_json 3 REQUIRED)
  add_subdirectory(src/sim)
  add_subdirectory(apps)
  list(APPEND VCORE_EXPORT_TARGETS vcore_sim)
endif()

if(VCORE_BUILD_DDS)
  find_package(CycloneDDS QUIET)
  if(CycloneDDS_FOUND AND VCORE_BUILD_SIM)
    add_subdirectory(src/dds)
    list(APPEND VCORE_EXPORT_TARGETS vcore_dds)
  else()
    message(STATUS "vcore: Cyclone DDS not found (or sim off); vcore::dds is not built")
  endif()
endif()

# ---------------------------------------------------------------------------
# Install and package
# ---------------------------------------------------------------------------
install(TARGETS ${VCORE_EXPORT_TARGETS} EXPORT vcoreTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/vcore DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES cmake/FindLibLBFGS.cmake cmake/FindCHOLMOD.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vcore)
install(EXPORT vcoreTargets NAMESPACE vcore:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vcore)
configure_package_config_file(cmake/vcoreConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/vcoreConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vcore)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/vcoreConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/vcoreConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/vcoreConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vcore)

# ---------------------------------------------------------------------------
# Tests, examples, benchmarks
# ---------------------------------------------------------------------------
if(VCORE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(VCORE_BUILD_EXAMPLES)
  enable_testing()
  add_subdirectory(examples)
endif()
if(VCORE_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(benchmarks)
endif()
if(VCORE_BUILD_FUZZERS)
  if(NOT VCORE_BUILD_SIM)
    message(FATAL_ERROR "VCORE_BUILD_FUZZERS needs VCORE_BUILD_SIM (fuzz_scenario parses scenarios)")
  endif()
  enable_testing()
  add_subdirectory(fuzz)
endif()
