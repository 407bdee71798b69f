// Threads: results are bitwise the same for 1, 2, 3 and 4 stepping threads (a trajectory with
// neighbour rebuilds and reorders, bed settling, resume from a state saved with another thread
// count, the contacts that go to the output), and the contact list's own mechanics (rebuild with a
// permutation carries the history, the reverse index, refusing a state that does not fit).
#include <gtest/gtest.h>

#include <cstring>
#include <set>
#include <tuple>

#include "app/lammps_data.h"
#include "sim/bed.h"
#include "sim/forces.h"
#include "tests/helpers.h"

namespace qs {
namespace {

template <class V>
bool same_bits(const V& x, const V& y) {
  return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])) == 0;
}

// The bottom of the shipped settled bed (examples/beds/bed8k_settled.data, y < 0.15 m: about
// 1,400 particles in a 0.24 m box, every one in contact) with a zeta = 3.5 intruder shot into it
// at 3 m/s, and a small skin: the list is rebuilt (and reordered, every build) many times, and
// every thread has hundreds of rows with contacts.
const std::vector<ParticleSpec<2>>& settled_slice() {
  static const std::vector<ParticleSpec<2>> bed = [] {
    const LammpsData d = read_lammps_data(std::string(QS_SOURCE_DIR) + "/examples/beds/bed8k_settled.data");
    std::vector<ParticleSpec<2>> out;
    for (const LammpsAtom& a : d.atoms)
      if (a.y - d.ylo < 0.15) {
        ParticleSpec<2> p;
        p.x = {a.x - d.xlo, a.y - d.ylo};
        p.radius = 0.5 * a.diameter;
        out.push_back(p);
      }
    return out;
  }();
  return bed;
}
constexpr double kSliceWidth = 0.24;

WorldSpec<2> moving_bed(bool rolling) {
  WorldSpec<2> s;
  s.materials = {test::bed_material(49.0, 0.5, 0.5), test::intruder_material(0.5, 0.5)};
  s.materials[0].rolling_friction = s.materials[1].rolling_friction = rolling ? 0.1 : 0.0;
  s.config.rolling = rolling;
  s.config.reorder_every = 1;
  s.config.skin = 1e-4;
  s.config.parallel_grain = 64;  // so that 4 threads all work on these 1,400 particles
  s.particles = settled_slice();
  s.walls = box_walls(kSliceWidth, 0.0, 0);
  ParticleSpec<2> q;
  q.radius = 8.75e-3;
  q.material = 1;
  q.x = {0.5 * kSliceWidth, intruder_release_height(s.particles, 0.5 * kSliceWidth, q.radius) + 1e-5};
  q.v = {0.0, -3.0};
  s.particles.push_back(q);
  return s;
}

// Everything a World's future depends on, as bytes (the save() visitor).
struct ByteSink {
  std::vector<unsigned char> bytes;
  template <class T>
  void operator()(const char*, const std::vector<T>& v) {
    const std::uint64_t n = v.size();
    put(&n, sizeof n);
    put(v.data(), n * sizeof(T));
  }
  template <class T>
  void operator()(const char*, const T& v) {
    put(&v, sizeof v);
  }
  void put(const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    bytes.insert(bytes.end(), c, c + n);
  }
};
struct ByteSource {
  const std::vector<unsigned char>& bytes;
  std::size_t at = 0;
  template <class T>
  void operator()(const char*, std::vector<T>& v) {
    std::uint64_t n = 0;
    get(&n, sizeof n);
    v.resize(n);
    get(v.data(), n * sizeof(T));
  }
  template <class T>
  void operator()(const char*, T& v) {
    get(&v, sizeof v);
  }
  void get(void* p, std::size_t n) {
    if (at + n > bytes.size()) throw ParameterError("ByteSource: truncated");
    if (n == 0) return;  // an empty vector's data() may be null: memcpy(nullptr, ..., 0) is undefined (UBSan)
    std::memcpy(p, bytes.data() + at, n);
    at += n;
  }
};
template <class W>
std::vector<unsigned char> state_bytes(const W& w) {
  ByteSink s;
  w.save(s);
  return s.bytes;
}

TEST(Threads, TrajectoryIsBitwiseTheSameForOneToFourThreads) {
  for (bool rolling : {false, true}) {
    std::vector<unsigned char> ref;
    std::vector<ContactRecord<double>> ref_contacts;
    std::vector<std::array<double, 2>> ref_walls;
    for (int t : {1, 2, 3, 4}) {
      WorldSpec<2> s = moving_bed(rolling);
      s.config.threads = t;
      World<2, double> w(s);
      const std::int64_t builds0 = w.neighbour_builds();
      w.run(3000);
      w.step(true);
      EXPECT_GT(w.neighbour_builds(), builds0 + 10) << "rebuilds and reorders happened";
      EXPECT_GT(w.contact_count(), 300u);
      const auto bytes = state_bytes(w);
      if (t == 1) {
        ref = bytes;
        ref_contacts = w.recorded_contacts();
        ref_walls = w.wall_forces();
        continue;
      }
      EXPECT_TRUE(bytes == ref) << "threads = " << t << ", rolling = " << rolling;
      ASSERT_EQ(w.recorded_contacts().size(), ref_contacts.size());
      for (std::size_t c = 0; c < ref_contacts.size(); ++c) {
        const auto &x = w.recorded_contacts()[c], &y = ref_contacts[c];
        EXPECT_TRUE(x.id_i == y.id_i && x.id_j == y.id_j && x.wall == y.wall && std::memcmp(&x.fn, &y.fn, 8) == 0 &&
                    std::memcmp(&x.ft, &y.ft, 8) == 0 && std::memcmp(&x.delta, &y.delta, 8) == 0)
            << "contact " << c << ", threads = " << t;
      }
      EXPECT_TRUE(same_bits(w.wall_forces(), ref_walls)) << "threads = " << t;
    }
  }
}

TEST(Threads, SinglePrecisionIsBitwiseTheSameForOneAndThreeThreads) {
  WorldSpec<2> a = moving_bed(false), b = moving_bed(false);
  a.config.threads = 1;
  b.config.threads = 3;
  World<2, float> wa(a), wb(b);
  wa.run(1500);
  wb.run(1500);
  EXPECT_TRUE(state_bytes(wa) == state_bytes(wb));
}

TEST(Threads, BedSettlingIsBitwiseTheSame) {
  std::vector<PairHistory<double>> ref_pairs;
  std::vector<unsigned char> ref;
  for (int t : {1, 2, 4}) {
    WorldSpec<2> s = moving_bed(false);
    s.particles.pop_back();  // the bed alone, settling further under background damping
    s.config.background_damping = 50;
    s.config.threads = t;
    World<2, double> w(s);
    const SettleReport r = settle(w, 1e-7, 500, 3000, {});
    EXPECT_EQ(r.steps, 3000);
    if (t == 1) {
      ref = state_bytes(w);
      ref_pairs = w.pair_histories();
      EXPECT_GT(ref_pairs.size(), 150u);
      continue;
    }
    EXPECT_TRUE(state_bytes(w) == ref) << "threads = " << t;
    EXPECT_EQ(w.pair_histories(), ref_pairs) << "threads = " << t;
  }
}

TEST(Threads, ResumeWithAnotherThreadCountContinuesBitwise) {
  WorldSpec<2> s = moving_bed(true);
  s.config.threads = 1;
  World<2, double> whole(s);
  whole.run(2400);
  for (int t : {2, 3, 4}) {
    s.config.threads = 1;
    World<2, double> first(s);
    first.run(1000);
    const auto saved = state_bytes(first);
    s.config.threads = t;
    World<2, double> second(s);
    ByteSource src{saved};
    second.load(src);
    EXPECT_EQ(src.at, saved.size()) << "load read every saved byte";
    EXPECT_EQ(second.threads(), t);
    second.run(1400);
    EXPECT_TRUE(state_bytes(second) == state_bytes(whole)) << "resumed with " << t << " threads";
  }
  // and back: saved with 4 threads, continued with 1
  s.config.threads = 4;
  World<2, double> first(s);
  first.run(1000);
  const auto saved = state_bytes(first);
  s.config.threads = 1;
  World<2, double> second(s);
  ByteSource src{saved};
  second.load(src);
  second.run(1400);
  EXPECT_TRUE(state_bytes(second) == state_bytes(whole));
}

// The lane kernel (four contacts at a time, sim/pair_lanes.h) against the scalar kernel: the same
// trajectory, history, recorded contacts and wall forces, bit for bit, for both normal laws,
// with and without rolling, on one and two threads.
TEST(Simd, LaneKernelGivesBitwiseTheScalarKernelsTrajectory) {
  if (!lane_kernel_available()) GTEST_SKIP() << "this CPU has no AVX2: only the scalar kernel runs";
  struct Case {
    NormalLaw law;
    bool rolling;
    int threads;
  };
  for (const Case c : {Case{NormalLaw::hertz, false, 1}, Case{NormalLaw::hertz, true, 1},
                       Case{NormalLaw::linear, false, 1}, Case{NormalLaw::hertz, true, 2}}) {
    std::vector<unsigned char> bytes[2];
    std::vector<ContactRecord<double>> contacts[2];
    std::vector<std::array<double, 2>> walls[2];
    for (const bool scalar : {true, false}) {
      force_scalar_kernels(scalar);
      WorldSpec<2> s = moving_bed(c.rolling);
      s.config.normal = c.law;
      s.config.threads = c.threads;
      World<2, double> w(s);
      const std::int64_t builds0 = w.neighbour_builds();
      w.run(1500);
      w.step(true);
      EXPECT_GT(w.neighbour_builds(), builds0 + 5) << "rebuilds and reorders happened";
      EXPECT_GT(w.contact_count(), 300u);
      EXPECT_STREQ(pair_kernel_name(), scalar ? "scalar" : "avx2 lanes");
      bytes[scalar] = state_bytes(w);
      contacts[scalar] = w.recorded_contacts();
      walls[scalar] = w.wall_forces();
    }
    force_scalar_kernels(false);
    const std::string what = std::string(c.law == NormalLaw::hertz ? "hertz" : "linear") +
                             (c.rolling ? " +rolling" : "") + ", threads = " + std::to_string(c.threads);
    EXPECT_TRUE(bytes[0] == bytes[1]) << what;
    ASSERT_EQ(contacts[0].size(), contacts[1].size()) << what;
    for (std::size_t k = 0; k < contacts[0].size(); ++k) {
      const auto &x = contacts[0][k], &y = contacts[1][k];
      EXPECT_TRUE(x.id_i == y.id_i && x.id_j == y.id_j && x.wall == y.wall && std::memcmp(&x.fn, &y.fn, 8) == 0 &&
                  std::memcmp(&x.ft, &y.ft, 8) == 0)
          << "contact " << k << ", " << what;
    }
    EXPECT_TRUE(same_bits(walls[0], walls[1])) << what;
  }
}

// A frictionless scene (every mu 0, walls too) skips the tangential pieces and the spin: its
// trajectory is the one the full kernels give at mu = 0 (a Coulomb cap of 0 makes them exactly
// zero), positions bit for bit and velocities equal in value (a zero may differ in its sign), on
// both kernels and on one and two threads; any friction, or rolling resistance, turns the skip off.
TEST(Simd, AFrictionlessSceneSkipsTheTangentialPiecesWithTheSameTrajectory) {
  struct Case {
    NormalLaw law;
    bool scalar;
    int threads;
  };
  for (const Case c :
       {Case{NormalLaw::hertz, false, 1}, Case{NormalLaw::hertz, true, 1}, Case{NormalLaw::linear, false, 1},
        Case{NormalLaw::hertz, false, 2}, Case{NormalLaw::hertz, true, 2}}) {
    if (!c.scalar && !lane_kernel_available()) continue;
    force_scalar_kernels(c.scalar);
    std::vector<double> x[2], v[2], w[2];
    for (const bool skip : {false, true}) {
      WorldSpec<2> s = moving_bed(false);
      s.materials[0].friction = s.materials[1].friction = 0;
      s.config.normal = c.law;
      s.config.threads = c.threads;
      s.config.skip_frictionless = skip;
      World<2, double> wd(s);
      EXPECT_EQ(wd.frictionless(), skip);
      wd.run(1500);
      EXPECT_GT(wd.contact_count(), 100u);  // a frictionless bed spreads, but keeps many contacts
      const auto& p = wd.particles();
      for (std::uint32_t id = 0; id < p.size(); ++id) {
        const std::size_t i = wd.slot_of(id);
        x[skip].push_back(p.x[0][i]), x[skip].push_back(p.x[1][i]);
        v[skip].push_back(p.v[0][i]), v[skip].push_back(p.v[1][i]);
        w[skip].push_back(p.w[0][i]);
      }
    }
    const std::string what = std::string(c.law == NormalLaw::hertz ? "hertz" : "linear") +
                             (c.scalar ? ", scalar" : ", lanes") + ", threads = " + std::to_string(c.threads);
    EXPECT_TRUE(same_bits(x[0], x[1])) << what;
    EXPECT_TRUE(v[0] == v[1]) << what;
    EXPECT_TRUE(w[0] == w[1]) << what;
    for (double spin : w[1]) ASSERT_EQ(spin, 0.0) << what;
  }
  force_scalar_kernels(false);
  // friction anywhere, or rolling resistance with rolling on: the full kernels
  WorldSpec<2> s = moving_bed(false);
  s.materials[0].friction = 0.1;
  s.materials[1].friction = 0;
  EXPECT_FALSE((World<2, double>(s).frictionless()));
  WorldSpec<2> r = moving_bed(true);
  r.materials[0].friction = r.materials[1].friction = 0;
  EXPECT_FALSE((World<2, double>(r).frictionless())) << "rolling resistance is on";
}

TEST(Threads, SetThreadsRefusesZero) {
  World<2, double> w(moving_bed(false));
  EXPECT_THROW(w.set_threads(0), ParameterError);
  w.set_threads(3);
  EXPECT_EQ(w.threads(), 3);
}

// ---- the contact list alone -----------------------------------------------------------------

TEST(ContactList, ReplacePairsCarriesHistoryThroughAPermutation) {
  // 4 slots, pairs (0,1) (0,2) (2,3); slots then reversed and the pairs listed the other way round
  ContactList<2, double> cl;
  cl.init(4, 1, true);
  const std::vector<std::uint32_t> id0 = {0, 1, 2, 3};
  cl.replace_pairs({0, 2, 2, 3, 3}, {1, 2, 3}, id0);
  cl.pair_history().tangential = {1.0, 2.0, 3.0};
  cl.pair_history().rolling = {0.1, 0.2, 0.3};
  cl.wall_history().tangential = {10, 11, 12, 13};
  cl.wall_history().rolling = {20, 21, 22, 23};
  const auto before = cl.pair_histories(id0);
  ASSERT_EQ(before.size(), 3u);
  // new slot s holds old slot 3 - s; new list: row 1 (old 2) has partner 3 (old 0),
  // row 0 (old 3) has partner 1 (old 2), row 2 (old 1) has partner 3 (old 0), plus a new pair (0, 2)
  const std::vector<std::uint32_t> old_of_new = {3, 2, 1, 0};
  cl.permute_walls(old_of_new);
  cl.replace_pairs({0, 2, 3, 4, 4}, {1, 2, 3, 3}, old_of_new);
  const std::vector<std::uint32_t> id1 = {3, 2, 1, 0};
  EXPECT_EQ(cl.pair_histories(id1), before) << "same histories by id, rolling sign kept by orientation";
  // the new pair (new slots 0, 2 = ids 3, 1) starts with no history
  EXPECT_EQ(cl.pair_history().tangential[1], 0.0);
  EXPECT_EQ(cl.wall_history().tangential, (std::vector<double>{13, 12, 11, 10}));
  EXPECT_EQ(cl.wall_history().rolling, (std::vector<double>{23, 22, 21, 20}));
  // the reverse index lists, for each slot, the entries where it is the partner, by row
  const auto &rs = cl.rev_start(), &re = cl.rev_entry(), &rr = cl.rev_row();
  EXPECT_EQ(rs, (std::vector<std::uint32_t>{0, 0, 1, 2, 4}));
  EXPECT_EQ(re, (std::vector<std::uint32_t>{0, 1, 2, 3}));
  EXPECT_EQ(rr, (std::vector<std::uint32_t>{0, 0, 1, 2}));
}

TEST(ContactList, EveryTouchingPairIsHandedOutOnce) {
  World<2, double> w(moving_bed(false));
  w.run(300);  // the intruder is pressing into the bed then
  const auto& p = w.particles();
  using Key = std::tuple<bool, std::uint32_t, std::uint32_t>;
  std::set<Key> brute, listed;
  const std::uint32_t intruder = static_cast<std::uint32_t>(p.size() - 1);
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double dx = p.x[0][i] - p.x[0][j], dy = p.x[1][i] - p.x[1][j], rs = p.radius[i] + p.radius[j];
      if (dx * dx + dy * dy < rs * rs) brute.insert({false, std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j])});
    }
    // walls of box_walls(0.24, 0, 0): floor y = 0, left x = 0, right x = 0.24
    if (p.x[1][i] < p.radius[i]) brute.insert({true, p.id[i], 0});
    if (p.x[0][i] < p.radius[i]) brute.insert({true, p.id[i], 1});
    if (kSliceWidth - p.x[0][i] < p.radius[i]) brute.insert({true, p.id[i], 2});
  }
  std::vector<Wall<2>> walls;
  for (const auto& ws : box_walls(kSliceWidth, 0.0, 0)) walls.push_back({ws.point, ws.normal, ws.material, ws.name});
  std::size_t intruder_contacts = 0;
  w.contacts().for_each_touching(p, walls, [&](const Touch<double>& c) {
    EXPECT_GT(c.delta, 0.0);
    const Key k = c.wall ? Key{true, p.id[c.i], static_cast<std::uint32_t>(c.j)}
                         : Key{false, std::min(p.id[c.i], p.id[c.j]), std::max(p.id[c.i], p.id[c.j])};
    EXPECT_TRUE(listed.insert(k).second) << "a contact handed out twice";
    if (!c.wall && (p.id[c.i] == intruder || p.id[c.j] == intruder)) ++intruder_contacts;
  });
  EXPECT_EQ(listed, brute);
  EXPECT_GT(listed.size(), 300u);
  EXPECT_GT(intruder_contacts, 0u) << "the intruder (3.9x the smallest radius) is in the list";
  EXPECT_EQ(w.contact_count(), listed.size());
}

TEST(ContactList, LoadRefusesAStateThatDoesNotFit) {
  World<2, double> a(moving_bed(false));
  a.run(200);
  auto bytes = state_bytes(a);
  // a World of another size refuses it, naming what does not fit
  WorldSpec<2> small = moving_bed(false);
  small.particles.resize(500);
  World<2, double> b(small);
  ByteSource src{bytes};
  try {
    b.load(src);
    FAIL() << "a state of more particles was loaded into a world of 500";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("does not fit"), std::string::npos) << e.what();
  }
}

// The frozen far field (SleepConfig): the sleep and wake decisions are serial and depend on the
// state alone, so the trajectory stays bitwise the same for any thread count; and with nothing
// asleep (an awake zone larger than the box) it is bitwise the trajectory without sleeping.
TEST(Threads, FrozenFarFieldIsBitwiseTheSameForOneToThreeThreads) {
  std::vector<unsigned char> ref;
  for (int t : {1, 2, 3}) {
    WorldSpec<2> s = moving_bed(false);
    s.config.threads = t;
    s.config.sleep.enabled = true;
    s.config.sleep.awake_distance = 0.04;
    s.config.sleep.speed = 0.05;  // m/s: this cut slice rings for a while; let its slow parts sleep
    World<2, double> w(s);
    std::size_t most = 0;
    for (int k = 0; k < 30; ++k) {
      w.run(100);
      most = std::max(most, w.asleep_count());
    }
    const double all = static_cast<double>(w.particles().size()) * 3000;
    if (t == 1) {
      ref = state_bytes(w);
      std::printf(
          "[measured] Threads.FrozenFarField: at most %zu of %zu asleep, %.1f %% of particle-steps integrated\n", most,
          w.particles().size(), 100 * w.awake_particle_steps() / all);
      EXPECT_GT(most, w.particles().size() / 2) << "the far bed fell asleep";
      EXPECT_LT(w.awake_particle_steps(), 0.8 * all);
      continue;
    }
    EXPECT_TRUE(state_bytes(w) == ref) << "threads = " << t;
  }
}

TEST(Threads, FrozenFarFieldWithNothingAsleepIsTheTrajectoryWithoutIt) {
  WorldSpec<2> a = moving_bed(false), b = moving_bed(false);
  a.config.threads = b.config.threads = 2;
  b.config.sleep.enabled = true;
  b.config.sleep.awake_distance = 10.0;  // m: everything is near the intruder
  World<2, double> wa(a), wb(b);
  wa.run(1500);
  wb.run(1500);
  EXPECT_EQ(wb.asleep_count(), 0u);
  const auto &pa = wa.particles(), &pb = wb.particles();
  EXPECT_TRUE(same_bits(pa.x[0], pb.x[0]) && same_bits(pa.x[1], pb.x[1]) && same_bits(pa.v[0], pb.v[0]) &&
              same_bits(pa.v[1], pb.v[1]) && same_bits(pa.w[0], pb.w[0]));
  EXPECT_TRUE(same_bits(wa.contacts().pair_history().tangential, wb.contacts().pair_history().tangential));
}

}  // namespace
}  // namespace qs
