// QS_TEST_THREADS=N runs every World of this test binary on N threads with a grain of one
// particle (sim/world.h, force_threads_for_tests): tests/CMakeLists.txt registers the
// verification groups a second time with it, so they pass at more than one thread count.
#include <cstdio>
#include <cstdlib>

#include "sim/world.h"

namespace {
const bool kForced = [] {
  const char* e = std::getenv("QS_TEST_THREADS");
  if (!e || !*e) return false;
  const int n = std::atoi(e);
  if (n < 1) {
    std::fprintf(stderr, "QS_TEST_THREADS=%s: must be an integer >= 1\n", e);
    std::exit(2);
  }
  qs::force_threads_for_tests(n);
  return true;
}();
}  // namespace
