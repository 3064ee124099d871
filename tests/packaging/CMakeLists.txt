# Packaging: the core without the optional dependencies, and the .deb.
# Not in a sanitizer build (scripts/test-sanitizers.sh): its static
# libraries need the sanitizer runtime in every consumer, and the packaging
# is checked on the Release build of scripts/test.sh.
if(VCORE_SANITIZE OR VCORE_BUILD_FUZZERS)
  return()
endif()
add_test(NAME packaging_core_only
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/core-only
          -DGENERATOR=${CMAKE_GENERATOR} -DLAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/core_only.cmake)
set_tests_properties(packaging_core_only PROPERTIES TIMEOUT 1200 RUN_SERIAL TRUE LABELS "packaging")

find_program(VCORE_DPKG_DEB dpkg-deb)
if(VCORE_DPKG_DEB)
  add_test(NAME packaging_deb
    COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DPROJECT_DIR=${PROJECT_SOURCE_DIR}
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/deb -DGENERATOR=${CMAKE_GENERATOR}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/deb.cmake)
  set_tests_properties(packaging_deb PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE LABELS "packaging")
endif()
