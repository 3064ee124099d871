# vcore-sim's command-line contract (exit codes, determinism across --jobs and --threads).
find_package(Python3 COMPONENTS Interpreter)
if(TARGET vcore-sim AND Python3_FOUND)
  add_test(NAME vcore_sim_cli
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_cli.py $<TARGET_FILE:vcore-sim>
                   ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(vcore_sim_cli PROPERTIES TIMEOUT 600)
endif()
