# Numbered examples, one feature each, each run by ctest (README, "Examples").
# An example that includes a vcore/sim/ header needs vcore::sim and is left
# out without it; 07_read_results.py reads what vcore-sim writes.
file(GLOB _vcore_examples ${CMAKE_CURRENT_SOURCE_DIR}/[0-9][0-9]_*.cpp)
foreach(src ${_vcore_examples})
  get_filename_component(_name ${src} NAME_WE)
  file(STRINGS ${src} _uses_sim REGEX "#include [<\"]vcore/sim/")
  if(_uses_sim AND NOT TARGET vcore::sim)
    continue()
  endif()
  add_executable(example_${_name} ${src})
  target_link_libraries(example_${_name} PRIVATE vcore::vcore vcore_warnings)
  if(_uses_sim)
    target_link_libraries(example_${_name} PRIVATE vcore::sim)
  endif()
  target_compile_definitions(example_${_name} PRIVATE VCORE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
    VCORE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_test(NAME example_${_name} COMMAND example_${_name})
  set_tests_properties(example_${_name} PROPERTIES TIMEOUT 300 LABELS "examples")
endforeach()

# 07: results.json and series.json in Python, on a run of 07_two_drones.yaml.
find_package(Python3 COMPONENTS Interpreter)
if(TARGET vcore-sim AND Python3_FOUND)
  set(_out ${CMAKE_CURRENT_BINARY_DIR}/07-results)
  add_test(NAME example_07_run COMMAND vcore-sim run ${CMAKE_CURRENT_SOURCE_DIR}/07_two_drones.yaml
           --out ${_out} --quiet --no-plots)
  set_tests_properties(example_07_run PROPERTIES FIXTURES_SETUP example_07 TIMEOUT 300 LABELS "examples")
  add_test(NAME example_07_read_results
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/07_read_results.py ${_out})
  set_tests_properties(example_07_read_results PROPERTIES FIXTURES_REQUIRED example_07 TIMEOUT 60 LABELS "examples")
endif()
