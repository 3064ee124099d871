# Sanitizer and fuzzer instrumentation of everything this project builds.
# Included by the top-level CMakeLists.txt before the first target, so the
# flags reach every library, test, example and program of the build.
#
#   -DVCORE_SANITIZE=address,undefined   ASan + UBSan (GCC or Clang); any
#                                        list -fsanitize= accepts
#   -DVCORE_BUILD_FUZZERS=ON             libFuzzer harnesses in fuzz/ (Clang
#                                        only); implies address,undefined
#                                        when VCORE_SANITIZE is empty
#
# Both are off by default; scripts/test-sanitizers.sh and scripts/fuzz.sh
# configure their own build folders with them (docs/testing.md).

set(VCORE_SANITIZE "" CACHE STRING
  "Comma-separated sanitizers for -fsanitize= on every target (e.g. address,undefined); empty: none")
option(VCORE_BUILD_FUZZERS "Build the libFuzzer harnesses in fuzz/ (Clang only)" OFF)

if(VCORE_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "VCORE_BUILD_FUZZERS needs Clang (libFuzzer); this build uses "
      "${CMAKE_CXX_COMPILER_ID}. Configure with -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang.")
  endif()
  if(VCORE_SANITIZE STREQUAL "")
    set(VCORE_SANITIZE "address,undefined" CACHE STRING
      "Comma-separated sanitizers for -fsanitize= on every target (e.g. address,undefined); empty: none" FORCE)
  endif()
endif()

if(NOT VCORE_SANITIZE STREQUAL "")
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "^(GNU|Clang)$")
    message(FATAL_ERROR "VCORE_SANITIZE needs GCC or Clang, not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  set(_vcore_san_flags -fsanitize=${VCORE_SANITIZE} -fno-omit-frame-pointer)
  if(VCORE_SANITIZE MATCHES "(^|,)undefined(,|$)")
    # Any undefined behaviour stops the program (and fails its test).
    list(APPEND _vcore_san_flags -fno-sanitize-recover=undefined)
  endif()
  add_compile_options(${_vcore_san_flags})
  add_link_options(-fsanitize=${VCORE_SANITIZE})
  message(STATUS "vcore: sanitizers ${VCORE_SANITIZE} on every target")
endif()

if(VCORE_BUILD_FUZZERS)
  # Coverage instrumentation for the libraries; the harnesses link the
  # libFuzzer driver themselves (-fsanitize=fuzzer, fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
