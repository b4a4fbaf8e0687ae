# Sanitizer and fuzzing instrumentation, included by the top-level CMakeLists.txt
# before any target is defined, so that every target (libraries, CLI, tests,
# fuzzers) is built the same way.
#
#   -DGRASPABILITY_SANITIZE=address,undefined
#       adds -fsanitize=<list> -fno-omit-frame-pointer to every compile and link
#       step; with "undefined" also -fno-sanitize-recover=undefined, so that any
#       undefined behaviour aborts the test that triggers it instead of printing
#       a warning nobody reads. Works with GCC and clang.
#   -DGRASPABILITY_BUILD_FUZZERS=ON  (clang only, CC=clang CXX=clang++)
#       builds fuzz/; implies GRASPABILITY_SANITIZE=address,undefined when it is
#       empty, and compiles every target with -fsanitize=fuzzer-no-link (coverage
#       feedback from the library code; the libFuzzer runtime is linked into the
#       fuzz targets only, other executables get the no-op hooks of the sanitizer
#       runtime).
#
# graspability_add_sanitizer_defaults(<executable>) compiles
# cmake/sanitizer_defaults.cpp into an executable of a sanitized build: the
# default ASan/LSan/UBSan options and the leak suppressions for third-party
# libraries live there, so that a test run by hand, by ctest or by
# gtest_discover_tests at build time behaves the same without any environment.

if(GRASPABILITY_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR
      "GRASPABILITY_BUILD_FUZZERS=ON needs clang (libFuzzer), but the C++ compiler is "
      "${CMAKE_CXX_COMPILER_ID}. Configure a separate build directory with "
      "CC=clang CXX=clang++ (Debian: apt-get install clang libclang-rt-14-dev).")
  endif()
  if(GRASPABILITY_SANITIZE STREQUAL "")
    set(GRASPABILITY_SANITIZE "address,undefined" CACHE STRING
        "Comma-separated sanitizers for every target, e.g. address,undefined (empty: none)" FORCE)
  endif()
endif()

set(GRASPABILITY_SANITIZER_DEFAULTS_SOURCE "")
if(NOT GRASPABILITY_SANITIZE STREQUAL "")
  message(STATUS "graspability: sanitizers ${GRASPABILITY_SANITIZE} on every target")
  add_compile_options(-fsanitize=${GRASPABILITY_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${GRASPABILITY_SANITIZE})
  if(GRASPABILITY_SANITIZE MATCHES "undefined")
    add_compile_options(-fno-sanitize-recover=undefined)
  endif()
  set(GRASPABILITY_SANITIZER_DEFAULTS_SOURCE ${CMAKE_CURRENT_LIST_DIR}/sanitizer_defaults.cpp)
endif()
if(GRASPABILITY_BUILD_FUZZERS)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

function(graspability_add_sanitizer_defaults target)
  if(GRASPABILITY_SANITIZER_DEFAULTS_SOURCE)
    target_sources(${target} PRIVATE ${GRASPABILITY_SANITIZER_DEFAULTS_SOURCE})
  endif()
endfunction()
