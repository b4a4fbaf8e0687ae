// Default options of the sanitizer runtimes, compiled into every executable
// of a sanitized build (GRASPABILITY_SANITIZE, see cmake/Sanitizers.cmake):
// tests, the CLI and the fuzzers behave the same whether ctest, a developer
// or gtest_discover_tests (at build time) runs them. The runtimes call these
// weak hooks at start-up; ASAN_OPTIONS, LSAN_OPTIONS and UBSAN_OPTIONS given
// in the environment are applied after them and win.
//
// Third-party libraries. With PCL 1.13 (FLANN, VTK 9.1 through pcl_io),
// OpenCV 4.6, FFTW 3.3, yaml-cpp 0.7 and GoogleTest 1.12 from Debian 12, the
// whole test suite and the fuzzers run clean with leak detection on: no
// suppression is needed, so none is listed (a suppression hides real leaks
// too). The project itself uses std::thread, not OpenMP, so libgomp's
// thread-pool "leaks" at exit do not occur. If a future dependency needs one,
// add "leak:<library or function>\n" to __lsan_default_suppressions() below
// with the reason.

extern "C" {

// detect_leaks=1: LeakSanitizer at exit; a leak fails the test.
// detect_stack_use_after_return=1: also catches references to dead stack frames.
// check_initialization_order=1, strict_init_order=1: static-initialisation order bugs.
// abort_on_error=0: exit with an error code (ctest reports the failure and the log).
const char* __asan_default_options() {
  return "detect_leaks=1:detect_stack_use_after_return=1:check_initialization_order=1:"
         "strict_init_order=1:abort_on_error=0";
}

// The build uses -fno-sanitize-recover=undefined, so the first UB ends the
// process; print where it came from.
const char* __ubsan_default_options() { return "print_stacktrace=1:halt_on_error=1"; }

// Leaks in third-party code that this project cannot fix: none needed (see above).
const char* __lsan_default_suppressions() { return ""; }

}  // extern "C"
