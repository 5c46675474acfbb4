// The sanitizer settings of a SOFTLAB_SANITIZE build, compiled into each of
// its executables (softlab, the tests, the fuzz targets) so that ctest,
// softlab run by a test and ranks started by mpirun all run with them, with
// no environment to set. ASAN_OPTIONS, UBSAN_OPTIONS and LSAN_OPTIONS still
// override them.

extern "C" {

// Leak checks on; every report stops the test that made it.
const char* __asan_default_options() { return "detect_leaks=1:check_initialization_order=1:strict_init_order=1"; }

const char* __ubsan_default_options() { return "print_stacktrace=1:halt_on_error=1"; }

// Memory that libraries softlab links keep for the life of the process
// (one-time allocations the operating system frees at exit), not softlab's:
// Open MPI and its runtime (evolve --mpi), and fontconfig, which OpenCV's
// video writer loads.
const char* __lsan_default_suppressions() {
  return "leak:libmpi.so\n"
         "leak:libopen-pal.so\n"
         "leak:libopen-rte.so\n"
         "leak:libpmix.so\n"
         "leak:libhwloc.so\n"
         "leak:libevent\n"
         "leak:mca_\n"
         "leak:libfontconfig.so\n";
}

}  // extern "C"
