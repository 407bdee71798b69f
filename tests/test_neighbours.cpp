// Neighbour list, contact history and determinism: every overlapping pair gets a force (also
// the largest-smallest pair, right after rebuilds and reordering), history survives rebuilds and
// reordering, and the same input gives bitwise the same trajectory.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <numbers>
#include <set>
#include <tuple>

#include "sim/bed.h"
#include "tests/helpers.h"

namespace qs {
namespace {

// A bed settled once with a 100x softer material (10x larger step), so the tests start dense.
const std::vector<ParticleSpec<2>>& settled_bed() {
  static const std::vector<ParticleSpec<2>> bed = [] {
    WorldSpec<2> s;
    Material soft = test::bed_material(49.0, 0.3, 0.5);
    soft.E /= 100;
    s.materials = {soft};
    s.config.background_damping = 30;
    BedGenSpec b;
    b.count = 300;
    b.width = 0.06;
    b.lattice_gap = 0.02;
    b.seed = 11;
    s.particles = generate_bed(b);
    s.walls = box_walls(b.width, 0.0, 0);
    World<2, double> w(s);
    w.run(static_cast<std::int64_t>(0.25 / w.dt()));
    std::vector<ParticleSpec<2>> out(s.particles.size());
    const auto& p = w.particles();
    for (std::size_t i = 0; i < p.size(); ++i) {
      auto& o = out[p.id[i]];
      o.x = {p.x[0][i], p.x[1][i]};
      o.radius = p.radius[i];
    }
    return out;
  }();
  return bed;
}

// A dense polydisperse bed with a zeta = 3.5 intruder (r = 8.75 mm vs r_min = 2.25 mm) arriving at
// 1 m/s.
WorldSpec<2> intruder_scene(int reorder_every, bool rolling = false) {
  WorldSpec<2> s;
  s.materials = {test::bed_material(49.0, 0.5, 0.5), test::intruder_material(0.5, 0.5)};
  s.materials[0].rolling_friction = rolling ? 0.1 : 0.0;
  s.materials[1].rolling_friction = rolling ? 0.1 : 0.0;
  s.config.rolling = rolling;
  s.config.reorder_every = reorder_every;
  s.particles = settled_bed();
  s.walls = box_walls(0.06, 0.0, 0);
  double top = 0;
  for (const auto& p : s.particles) top = std::max(top, p.x[1] + p.radius);
  ParticleSpec<2> q;
  q.radius = 8.75e-3;
  q.material = 1;
  q.x = {0.03, top + q.radius + 1e-4};
  q.v = {0.0, -2.0};
  s.particles.push_back(q);
  return s;
}

using Key = std::tuple<bool, std::uint32_t, std::uint32_t>;

std::set<Key> brute_force_overlaps(const World<2, double>& w) {
  const auto& p = w.particles();
  std::set<Key> out;
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double dx = p.x[0][i] - p.x[0][j], dy = p.x[1][i] - p.x[1][j], rs = p.radius[i] + p.radius[j];
      if (dx * dx + dy * dy < rs * rs) out.insert({false, std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j])});
    }
    // walls of box_walls(0.06, 0, 0): floor y = 0, left x = 0, right x = 0.06
    if (p.x[1][i] < p.radius[i]) out.insert({true, p.id[i], 0});
    if (p.x[0][i] < p.radius[i]) out.insert({true, p.id[i], 1});
    if (0.06 - p.x[0][i] < p.radius[i]) out.insert({true, p.id[i], 2});
  }
  return out;
}

TEST(Neighbours, EveryOverlappingPairGetsAForce) {
  World<2, double> w(intruder_scene(1));
  const std::uint32_t intruder = static_cast<std::uint32_t>(w.particles().size() - 1);
  std::size_t checked = 0, intruder_contacts = 0;
  std::int64_t builds_seen = w.neighbour_builds();
  for (int round = 0; round < 40; ++round) {
    w.run(500);
    w.step(true);  // record this step's contacts
    std::set<Key> recorded;
    for (const auto& c : w.recorded_contacts()) {
      ASSERT_GT(c.delta, 0.0) << "a recorded contact without overlap";
      recorded.insert(c.wall ? Key{true, c.id_i, c.id_j}
                             : Key{false, std::min(c.id_i, c.id_j), std::max(c.id_i, c.id_j)});
      if (!c.wall && (c.id_i == intruder || c.id_j == intruder)) ++intruder_contacts;
    }
    // the positions now are those the step's forces saw, up to the second half kick (which does
    // not move particles), so the brute-force overlap set must match exactly
    EXPECT_EQ(recorded, brute_force_overlaps(w)) << "round " << round;
    checked += recorded.size();
  }
  EXPECT_GT(w.neighbour_builds(), builds_seen + 10) << "rebuilds and reorders happened in between";
  EXPECT_GT(checked, 5000u);
  EXPECT_GT(intruder_contacts, 10u) << "the largest-smallest pairs were exercised";
}

// wall histories as comparable tuples (id, wall, xi, xi_r), sorted by (id, wall)
std::vector<std::tuple<std::uint32_t, std::uint32_t, double, double>> walls_of(const World<2, double>& w) {
  std::vector<std::tuple<std::uint32_t, std::uint32_t, double, double>> out;
  for (const auto& h : w.wall_histories()) out.emplace_back(h.id, h.wall, h.xi, h.xi_r);
  return out;
}

TEST(Neighbours, HistorySurvivesRebuildAndReorder) {
  for (bool rolling : {false, true}) {
    World<2, double> w(intruder_scene(0, rolling));
    w.run(20000);
    const auto before = w.pair_histories();
    const auto walls_before = walls_of(w);
    ASSERT_GT(before.size(), 20u) << "sheared contacts exist";
    ASSERT_GE(walls_before.size(), 2u) << "sheared wall contacts exist";
    const auto ids_before = w.particles().id;
    w.rebuild_neighbours(true);
    EXPECT_NE(w.particles().id, ids_before) << "the reorder moved particles to other slots";
    EXPECT_EQ(w.pair_histories(), before) << "reorder, rolling = " << rolling;
    EXPECT_EQ(walls_of(w), walls_before) << "wall histories across a reorder, rolling = " << rolling;
    w.rebuild_neighbours(false);
    EXPECT_EQ(w.pair_histories(), before) << "rebuild, rolling = " << rolling;
    EXPECT_EQ(walls_of(w), walls_before) << "wall histories across a rebuild, rolling = " << rolling;
  }
}

TEST(Neighbours, ReorderingDoesNotChangeThePhysics) {
  // same scene, slots reordered at every build vs never: only the summation order differs, so the
  // states agree to rounding (a dropped history would show as a difference of order 1e-3 or more)
  World<2, double> a(intruder_scene(0)), b(intruder_scene(1));
  a.run(5000);
  b.run(5000);
  EXPECT_GT(b.neighbour_builds(), 5);
  const auto &pa = a.particles(), &pb = b.particles();
  double worst = 0;
  for (std::size_t i = 0; i < pa.size(); ++i) {
    const std::size_t j = b.slot_of(pa.id[i]);
    worst = std::max({worst, std::abs(pa.x[0][i] - pb.x[0][j]), std::abs(pa.x[1][i] - pb.x[1][j])});
  }
  // not bitwise: reordering changes the order in which a particle's contact forces are summed, so
  // the states differ by rounding that the dense packing amplifies (measured 5.7e-11 m after 5000
  // steps); the histories themselves are compared exactly in HistorySurvivesRebuildAndReorder
  std::printf("[measured] Neighbours.ReorderingDoesNotChangeThePhysics: worst position difference %.3e m\n", worst);
  EXPECT_LT(worst, 1e-9);  // metres, positions of order 0.1 m
}

// The largest-smallest pair, directly: an intruder (r = 8.75 mm) in a field of small particles
// (r = 2.25 .. 2.75 mm; the cells are sized for them) touched by the smallest one from 24
// directions, right after a rebuild with reordering: every one of those contacts gets a force.
TEST(Neighbours, IntruderTouchedByTheSmallestParticleFromEveryDirection) {
  for (int k = 0; k < 24; ++k) {
    const double a = 2 * std::numbers::pi * k / 24, R = 8.75e-3, r = 2.25e-3;
    WorldSpec<2> s;
    s.config = test::no_gravity();
    s.materials = {test::bed_material(49.0, 0.5, 0.5), test::intruder_material(0.5, 0.5)};
    for (int i = 0; i < 40; ++i) {  // a sparse field of small particles far from the intruder
      ParticleSpec<2> p;
      p.radius = i % 2 ? 2.75e-3 : 2.5e-3;
      p.x = {-0.06 + 0.01 * (i % 12), -0.06 + 0.01 * (i / 12)};
      s.particles.push_back(p);
    }
    ParticleSpec<2> big, small;
    big.radius = R;
    big.material = 1;
    big.x = {0.05, 0.05};
    small.radius = r;
    small.x = {big.x[0] + (R + r - 1e-6) * std::cos(a), big.x[1] + (R + r - 1e-6) * std::sin(a)};
    s.particles.push_back(big);
    s.particles.push_back(small);
    World<2, double> w(s);
    w.rebuild_neighbours(true);
    w.step(true);
    const std::uint32_t ib = 40, is = 41;
    int found = 0;
    for (const auto& c : w.recorded_contacts())
      if (!c.wall && ((c.id_i == ib && c.id_j == is) || (c.id_i == is && c.id_j == ib))) {
        ++found;
        EXPECT_GT(c.fn, 0.0);
      }
    EXPECT_EQ(found, 1) << "direction " << 15 * k << " deg";
  }
}

template <class V>
bool same_bits(const V& x, const V& y) {
  return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])) == 0;
}

TEST(Determinism, SameInputGivesBitwiseTheSameTrajectory) {
  World<2, double> a(intruder_scene(1, true)), b(intruder_scene(1, true));
  a.run(5000);
  b.run(5000);
  const auto &pa = a.particles(), &pb = b.particles();
  EXPECT_TRUE(same_bits(pa.id, pb.id));
  for (int d = 0; d < 2; ++d) {
    EXPECT_TRUE(same_bits(pa.x[d], pb.x[d]));
    EXPECT_TRUE(same_bits(pa.v[d], pb.v[d]));
  }
  EXPECT_TRUE(same_bits(pa.w[0], pb.w[0]));
  EXPECT_EQ(a.pair_histories(), b.pair_histories());
}

TEST(Precision, SinglePrecisionBuildRunsACollision) {
  // the type is a compile-time parameter: float instantiates and keeps e within 2 % here
  const Material m = test::bed_material(49.0, 0.5, 0.5);
  World<2, float> w(test::binary_collision(m, m, 2.5e-3, 2.5e-3, 1.0, NormalLaw::hertz));
  w.run(400);
  const auto& p = w.particles();
  const double ratio = std::abs(double(p.v[0][w.slot_of(1)]) - p.v[0][w.slot_of(0)]) / 1.0;
  EXPECT_NEAR(ratio, 0.5, 0.01);
}

}  // namespace
}  // namespace qs
