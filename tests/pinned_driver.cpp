// Prints the pinned scene's state hash and trajectory numbers (tests/repro_compilers.sh builds this
// with several compilers and flags to measure how reproducible the pinned values are).
#include <cstdio>

#include "sim/state_hash.h"
#include "tests/pinned_scene.h"

int main() {
  qs::World<2, double> w(qs::test::pinned_scene());
  w.run(qs::test::kPinnedSteps);
  const auto& p = w.particles();
  const std::size_t i = w.slot_of(80), b = w.slot_of(0);
  std::printf("hash %016llx intruder_y %.17g intruder_vy %.17g bed0_x %.17g contacts %zu\n",
              static_cast<unsigned long long>(qs::state_hash(w)), p.x[1][i], p.v[1][i], p.x[0][b], w.contact_count());
  return 0;
}
