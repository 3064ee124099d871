# libFuzzer harnesses (VCORE_BUILD_FUZZERS=ON, Clang; cmake/VcoreSanitize.cmake
# instruments the libraries). scripts/fuzz.sh builds, seeds and runs them;
# docs/testing.md, "Sanitizers and fuzzing".
function(vcore_add_fuzzer name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} vcore_warnings)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

vcore_add_fuzzer(fuzz_codec vcore::vcore)        # comm::decode, round trip, validate
vcore_add_fuzzer(fuzz_scenario vcore::sim)       # sim::parse_scenario

# Real encoded messages of a small simulated swarm, the seeds of fuzz_codec.
add_executable(gen_codec_seeds gen_codec_seeds.cpp)
target_link_libraries(gen_codec_seeds PRIVATE vcore::vcore vcore_warnings)

# ctest: every seed through its harness once, without mutation.
set(_seeds ${CMAKE_CURRENT_BINARY_DIR}/ctest-seeds)
add_test(NAME fuzz_codec_generate_seeds COMMAND gen_codec_seeds ${_seeds}/codec)
set_tests_properties(fuzz_codec_generate_seeds PROPERTIES FIXTURES_SETUP fuzz_codec_seeds TIMEOUT 300)
add_test(NAME fuzz_codec_seed_corpus COMMAND fuzz_codec -runs=0 ${_seeds}/codec)
set_tests_properties(fuzz_codec_seed_corpus PROPERTIES FIXTURES_REQUIRED fuzz_codec_seeds TIMEOUT 300)

file(GLOB _scenario_seeds ${PROJECT_SOURCE_DIR}/scenarios/*.yaml)
list(APPEND _scenario_seeds ${PROJECT_SOURCE_DIR}/tests/consumer/tiny.yaml)
# Files (not a folder) as arguments: libFuzzer runs each once and writes nothing.
add_test(NAME fuzz_scenario_seed_corpus COMMAND fuzz_scenario ${_scenario_seeds})
set_tests_properties(fuzz_scenario_seed_corpus PROPERTIES TIMEOUT 300)
