// Default options of the sanitizer runtimes for the executables of a
// sanitized build (GRASPABILITY_SANITIZE, see cmake/Sanitizers.cmake). The
// runtimes call these weak hooks at start-up; options given in ASAN_OPTIONS,
// LSAN_OPTIONS or UBSAN_OPTIONS are applied after them and win.

extern "C" {

// detect_leaks: LeakSanitizer runs at exit (a leak fails the test).
// detect_stack_use_after_return: catches references to dead stack frames.
// check_initialization_order / strict_init_order: static-init order fiasco.
// detect_odr_violation=0: ...
const char* __asan_default_options() {
  return "detect_leaks=1:detect_stack_use_after_return=1:check_initialization_order=1:"
         "strict_init_order=1:print_suppressions=0";
}

const char* __ubsan_default_options() { return "print_stacktrace=1:halt_on_error=1"; }

// Leaks in third-party libraries that this project cannot fix.
const char* __lsan_default_suppressions() { return ""; }

}  // extern "C"
