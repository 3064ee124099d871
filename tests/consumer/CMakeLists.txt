# A downstream project: built against the *installed* vcore package (or the
# contents of its .deb). -DVCORE_COMPONENTS / -DVCORE_OPTIONAL_COMPONENTS
# choose what find_package asks for; -DVCORE_EXAMPLES_DIR builds example 03
# (README, "Use it in your project") when vcore::sim is there.
cmake_minimum_required(VERSION 3.22)
project(vcore_consumer LANGUAGES CXX)

# What find_package(vcore) may not change of this project's CMake state.
set(_watched CMAKE_MODULE_PATH CMAKE_PREFIX_PATH CMAKE_CXX_FLAGS CMAKE_CXX_STANDARD CMAKE_CXX_EXTENSIONS
    CMAKE_POSITION_INDEPENDENT_CODE BUILD_SHARED_LIBS CMAKE_FIND_LIBRARY_SUFFIXES CMAKE_BUILD_TYPE)
set(CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake-modules-of-the-consumer")
foreach(v ${_watched})
  set(_before_${v} "${${v}}")
endforeach()
get_cmake_property(_vars_before VARIABLES)

set(_args)
if(VCORE_COMPONENTS)
  list(APPEND _args COMPONENTS ${VCORE_COMPONENTS})
endif()
if(VCORE_OPTIONAL_COMPONENTS)
  list(APPEND _args OPTIONAL_COMPONENTS ${VCORE_OPTIONAL_COMPONENTS})
endif()
find_package(vcore 0.1 CONFIG REQUIRED ${_args})

foreach(v ${_watched})
  if(NOT "${${v}}" STREQUAL "${_before_${v}}")
    message(FATAL_ERROR "find_package(vcore) changed ${v}: '${_before_${v}}' -> '${${v}}'")
  endif()
endforeach()
get_cmake_property(_vars_after VARIABLES)
foreach(v ${_vars_after})
  if(v MATCHES "^_vcore" AND NOT v IN_LIST _vars_before)
    message(FATAL_ERROR "find_package(vcore) left its variable ${v} behind")
  endif()
endforeach()
foreach(c octomap sim dds)
  message(STATUS "consumer: vcore_${c}_FOUND=${vcore_${c}_FOUND}")
endforeach()

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE vcore::vcore)
if(TARGET vcore::octomap)
  add_executable(consumer_octomap main_octomap.cpp)
  target_link_libraries(consumer_octomap PRIVATE vcore::octomap)
endif()
if(TARGET vcore::sim AND VCORE_EXAMPLES_DIR)
  add_executable(formation ${VCORE_EXAMPLES_DIR}/03_formation_bus.cpp)
  target_link_libraries(formation PRIVATE vcore::sim)
endif()
