// Linked into every executable of a sanitized build (CBTRL_SANITIZE): the options
// the suite needs, so that a bare `ctest`, a test's child processes and a
// sanitized `cbtrl` run as scripts/test.sh does. ASAN_OPTIONS / UBSAN_OPTIONS /
// OPENBLAS_NUM_THREADS in the environment still win.
#include <cstdlib>

extern "C" {
// new_delete_type_mismatch=0: Fast DDS 2.9 itself deletes RTPSWriter with a
// mismatched size (RTPSWriter::~RTPSWriter); our code is checked by the rest.
const char* __asan_default_options() { return "detect_leaks=1:abort_on_error=1:new_delete_type_mismatch=0"; }
const char* __ubsan_default_options() { return "print_stacktrace=1:halt_on_error=1"; }

void openblas_set_num_threads(int threads);  // OpenBLAS's own API: the sanitized build's products are there
}

namespace {
// One OpenBLAS thread: deterministic products, and no oversubscription when two
// tests run side by side. OpenBLAS read its variable when it was loaded; set here.
[[gnu::constructor]] void oneOpenBlasThread() {
  if (std::getenv("OPENBLAS_NUM_THREADS") == nullptr) openblas_set_num_threads(1);
}
}  // namespace
