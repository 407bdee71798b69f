// Pinned reference outputs (in the manner of Box2D's determinism hash and MercuryDPM's self-tests):
// the final state hash and a few trajectory numbers of a small fixed scene (tests/pinned_scene.h)
// are written below. A change that moves them must update them on purpose: tests/README.md says
// how (one line each, with the reason in the commit message).
#include <gtest/gtest.h>

#include <cstdio>

#include "sim/state_hash.h"
#include "tests/pinned_scene.h"

namespace qs {
namespace {

// ---- the pinned values: update deliberately (tests/README.md, "Pinned reference outputs") ------
constexpr std::uint64_t kPinnedHash = 0x0a526e7bc25950f7ull;
constexpr double kPinnedIntruderY = 0.036147398569180436, kPinnedIntruderVy = -0.74964445941016755;
constexpr double kPinnedBed0X = 0.0030033095598220824;
constexpr std::size_t kPinnedContacts = 31;
// -------------------------------------------------------------------------------------------------

TEST(Pinned, SmallSceneFinalStateMatchesThePinnedHashAndTrajectory) {
  World<2, double> w(test::pinned_scene());
  w.run(test::kPinnedSteps);
  const auto& p = w.particles();
  const std::size_t i = w.slot_of(80), b = w.slot_of(0);
  const std::uint64_t h = state_hash(w);
  std::printf("[measured] Pinned: hash %016llx intruder_y %.17g intruder_vy %.17g bed0_x %.17g contacts %zu\n",
              static_cast<unsigned long long>(h), p.x[1][i], p.v[1][i], p.x[0][b], w.contact_count());
  // the trajectory numbers first: they say how far a change moved the result (1e-12 relative is
  // rounding-level, e.g. a new summation order; more is a change of the physics)
  EXPECT_NEAR(p.x[1][i], kPinnedIntruderY, 1e-12 * std::abs(kPinnedIntruderY)) << "intruder height, m";
  EXPECT_NEAR(p.v[1][i], kPinnedIntruderVy, 1e-12 * std::abs(kPinnedIntruderVy)) << "intruder velocity, m/s";
  EXPECT_NEAR(p.x[0][b], kPinnedBed0X, 1e-12 * std::abs(kPinnedBed0X)) << "bed particle 0, x, m";
  EXPECT_EQ(w.contact_count(), kPinnedContacts);
  EXPECT_EQ(h, kPinnedHash) << "the final state differs bitwise from the pinned one: if intended, update "
                               "kPinnedHash (tests/README.md)";
}

}  // namespace
}  // namespace qs
