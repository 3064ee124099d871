# One folder per module. vcore_add_test(name SOURCES ... [LIBS ...]) builds a
# gtest executable and registers its cases with ctest.
function(vcore_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE vcore::vcore ${T_LIBS} GTest::gtest_main vcore_warnings)
  target_compile_definitions(${name} PRIVATE
    VCORE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
    VCORE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

file(GLOB _vcore_test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${_vcore_test_dirs})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    get_filename_component(_name ${dir} NAME)
    if(NOT _name STREQUAL "consumer")
      add_subdirectory(${dir})
    endif()
  endif()
endforeach()

# The installed package, used the way a downstream project uses it.
add_test(NAME consumer_find_package
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
          -DPROJECT_DIR=${PROJECT_SOURCE_DIR}
          -DWORK_DIR=${CMAKE_BINARY_DIR}/consumer-test -DGENERATOR=${CMAKE_GENERATOR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
set_tests_properties(consumer_find_package PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)

# The committed tree, cloned into an empty folder, builds and passes the
# tests that read data/ (registered only in a git checkout: it clones HEAD,
# so uncommitted changes are not part of what it proves).
if(EXISTS "${PROJECT_SOURCE_DIR}/.git")
  add_test(NAME fresh_clone_self_contained
    COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DWORK_DIR=${CMAKE_BINARY_DIR}/fresh-clone-test
            -DGENERATOR=${CMAKE_GENERATOR} -DLAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/fresh_clone.cmake)
  set_tests_properties(fresh_clone_self_contained PROPERTIES TIMEOUT 1800 RUN_SERIAL TRUE)
endif()
