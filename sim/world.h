#pragma once
// The DEM world: particles, walls, contacts and the time step.
//
// Design note. A World is built once from a WorldSpec (materials, particles, walls, options);
// everything is validated there (world_setup.cpp) and refused with a ParameterError naming the
// parameter and its allowed range. A step is the fixed list of stages in stage.h, each a
// member function run from one table indexed by Stage and timed into StageTimes:
//
//   integrate   half kick and drift (integrator.h); the kernels' view with the predicted velocity
//   neighbours  rebuild the contact list when a particle moved more than skin/2 since the last
//               build (neighbours.h finds the pairs, contacts.h carries their history); every
//               reorder_every builds, reorder the slots by cell first
//   forces      body forces: gravity and optional background viscous damping (forces.h)
//   contacts    particle-particle contact forces over the half list (forces.h)
//   walls       particle-wall contact forces over the near-wall list; overlap check
//   integrate2  second half kick; non-finite check (diagnostics.cpp)
//   record      energy-growth check every energy_check_every steps (diagnostics.cpp)
//
// The contact laws see the predicted velocity v(t + dt/2) + dt/2 a(t) at the new positions
// x(t + dt), i.e. the velocity at the end of the step extrapolated with the old acceleration
// (not the half-step velocity). Owners of state: the particles (particles.h), the force
// accumulator, the contact list (contacts.h), the clock and the energy reference; walls have
// none. save/load visit each owner's fields once (visit_state), so the checkpoint and any other
// file that stores a World list no field themselves.
// Threads (SimConfig::threads): the loops over particles and the pair kernel are split among
// OpenMP threads in a way that leaves every sum in the one-thread order (forces.h), so the same
// spec gives bitwise the same trajectory for any thread count. Kernels are written for D = 2;
// the layout and the types are generic in D and T.

#include <array>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "sim/contact_laws.h"
#include "sim/contacts.h"
#include "sim/core.h"
#include "sim/diagnostics.h"
#include "sim/forces.h"
#include "sim/material.h"
#include "sim/neighbours.h"
#include "sim/particles.h"
#include "sim/stage.h"
#include "sim/timestep.h"
#include "sim/walls.h"

namespace qs {

template <int D>
struct ParticleSpec {
  VecD<D> x{};                         // position, m
  VecD<D> v{};                         // velocity, m/s
  std::array<double, rot_dof<D>> w{};  // angular velocity, rad/s
  double radius = 2.5e-3;              // m
  int material = 0;                    // index into WorldSpec::materials
};

/// A rigid plane wall: points p with (p - point) . normal >= 0 are inside.
template <int D>
struct WallSpec {
  std::string name = "wall";
  VecD<D> point{};
  VecD<D> normal{};  // towards the particles; normalised at set-up
  int material = 0;
};

/// The frozen far field (Box2D-style sleeping, as a lever of the speed/accuracy trade). Every
/// check_every steps, in slot order: a particle farther than awake_distance from every particle of
/// anchor_material (the intruder), slower than speed (|v| and |w| r), whose net force could not
/// change its speed by `speed` over the quiet window (its contact forces balance and are quiet),
/// for quiet_checks checks in a row, falls asleep: velocity and spin zero, no integration, its
/// contacts with other sleepers and walls not evaluated (they are static; their history is kept).
/// A sleeper wakes when it comes within awake_distance of an anchor, or when a touching awake
/// partner moves faster than speed (a moving neighbour, hence a force change, reached it); until it
/// wakes (at most check_every steps) it acts on its awake partners as a fixed body. Recorded steps
/// evaluate every contact with the full kernel, so written contacts are complete; a frozen run's
/// bits depend on which steps are recorded, i.e. on the frame interval (measured, cause not traced:
/// docs/trade.md). The decisions depend on the state alone, so the trajectory stays bitwise
/// independent of the thread count.
struct SleepConfig {
  bool enabled = false;
  int anchor_material = 1;
  double awake_distance = 0.04;  // m, centre to centre
  double speed = 1e-4;           // m/s
  int check_every = 10;          // steps
  int quiet_checks = 10;         // checks in a row
};

template <int D>
struct SimConfig {
  NormalLaw normal = NormalLaw::hertz;
  bool rolling = false;  // rolling resistance piece on/off
  VecD<D> gravity = [] {
    VecD<D> g{};
    g[1] = -9.81;
    return g;
  }();                 // m/s^2
  double skin = 1e-3;  // Verlet skin, m
  TimeStepRule dt;
  double tangential_damping_ratio = 1.0;  // eta_t / eta_n (LAMMPS mindlin damping 1.0)
  // when every friction coefficient (and rolling one, with rolling on) is 0, skip the tangential
  // and rolling pieces and the spin: they are exactly zero then (false: evaluate them anyway, to
  // measure the saving: `bench --friction 0 --full-work`)
  bool skip_frictionless = true;
  double linear_kt_ratio = 2.0 / 7.0;     // k_t / k_n for the linear law
  double linear_kn = 0.0;                 // N/m; 0 = matched to the Hertz duration at linear_v_ref
  double linear_v_ref = 1.0;              // m/s
  double background_damping = 0.0;        // F -= c m v, 1/s (bed settling)
  double max_overlap_fraction = 0.05;     // of the smaller radius; beyond it the run stops
  int reorder_every = 10;                 // neighbour builds between reorders; 0 = never
  int energy_check_every = 1000;          // steps between energy-growth checks; 0 = off
  double energy_growth_tolerance = 0.02;  // relative growth of total energy that stops the run
  double large_radius_factor = 2.0;       // r > factor * median radius: searched outside the cells
  int threads = 1;                        // stepping threads, >= 1 (the result does not depend on it)
  int parallel_grain = 2000;              // particles per thread at least; fewer threads run otherwise
  SleepConfig sleep;                      // the frozen far field (off by default)
};

/// The number of threads "all cores" means here (std::thread::hardware_concurrency, >= 1).
int hardware_threads();

/// Test hook: with n > 0, every World built afterwards runs n threads with a grain of 1 particle
/// (so even a two-particle world takes the threaded paths), whatever its SimConfig says; 0 undoes
/// it. The test driver sets it from QS_TEST_THREADS, to run the verification groups at several
/// thread counts (tests/CMakeLists.txt). set_threads() still overrides it afterwards.
void force_threads_for_tests(int n);

template <int D>
struct WorldSpec {
  SimConfig<D> config;
  std::vector<Material> materials;
  std::vector<ParticleSpec<D>> particles;
  std::vector<WallSpec<D>> walls;
};

/// One recorded contact, forces on the first particle in the contact frame.
template <class T>
struct ContactRecord {
  std::uint32_t id_i, id_j;  // persistent particle ids; id_j = wall index for wall contacts
  bool wall;                 // true for particle-wall contacts
  T fn, ft;                  // normal and tangential force, N
  T delta;                   // overlap, m
};

struct StepLimits {
  double dt_limit = 0;       // stability limit, s
  double rayleigh_min = 0;   // smallest Rayleigh time among particle materials, s
  double contact_min = 0;    // shortest contact duration at the rule's impact speed, s
  std::string limit_reason;  // which pair/material sets the limit
};

template <int D = kDefaultDim, class T = DefaultReal>
class World {
  static_assert(D == 2, "kernels exist for D = 2 only; the layout is generic");

 public:
  static constexpr int R = rot_dof<D>;
  explicit World(const WorldSpec<D>& spec);

  /// Advances one time step. With record = true the contact forces of this step are kept.
  void step(bool record = false);
  void run(std::int64_t nsteps) {
    for (std::int64_t k = 0; k < nsteps; ++k) step();
  }

  // state
  const Particles<D, T>& particles() const { return p_; }
  Particles<D, T>& particles_mut() { return p_; }
  const ContactList<D, T>& contacts() const { return contacts_; }
  double time() const { return time_; }
  std::int64_t step_count() const { return step_; }
  double dt() const { return dt_; }
  const StepLimits& limits() const { return limits_; }
  std::size_t slot_of(std::uint32_t id) const;  // current slot of a persistent id
  int threads() const { return cfg_.threads; }
  /// The threads the loops use: threads, but at least parallel_grain particles per thread.
  int active_threads() const;
  /// Sets the number of stepping threads (>= 1); the trajectory does not depend on it.
  void set_threads(int n);

  // diagnostics
  EnergyReport energy() const;
  void reset_energy_reference();
  const StageTimes& stage_times() const { return times_; }
  /// Frozen far field: [N] in slot order, non-zero = asleep (empty when sleeping is off).
  const std::vector<std::uint8_t>& asleep() const { return asleep_; }
  /// Whether the steps skip the tangential and rolling pieces and the spin (every mu is 0).
  bool frictionless() const { return frictionless_; }
  std::size_t asleep_count() const;
  /// Particle-steps integrated so far (asleep particles not counted), for the cost figures.
  double awake_particle_steps() const { return awake_steps_; }
  std::int64_t neighbour_builds() const { return contacts_.builds(); }
  std::size_t neighbour_pairs() const { return contacts_.num_pairs(); }
  std::size_t contact_count() const;  // overlapping pairs + wall contacts, now
  const std::vector<ContactRecord<T>>& recorded_contacts() const { return records_; }
  /// Force and torque on each slot in the last force evaluation, [N].
  const std::vector<ForceAcc<T>>& forces() const { return forces_; }
  const std::vector<std::array<double, D>>& wall_forces() const { return wall_force_; }
  const PairCoeffs<T>& coeffs(int mi, int mj) const { return coeffs_[mi * nmat_ + mj]; }
  const std::vector<Material>& materials() const { return materials_; }
  std::size_t num_walls() const { return walls_.size(); }
  /// Bytes held by the World's arrays (capacities), for the memory-per-particle figure.
  std::size_t memory_bytes() const;

  using PairHistory = qs::PairHistory<T>;
  using WallHistory = qs::WallHistory<T>;
  /// Every non-zero pair history, sorted by (id_a, id_b).
  std::vector<PairHistory> pair_histories() const { return contacts_.pair_histories(p_.id); }
  /// Sets the contact history of pairs (by persistent ids) that are in the contact list now;
  /// pairs not in the list are ignored. Used to restore a saved bed.
  void set_pair_histories(const std::vector<PairHistory>& h) { contacts_.set_pair_histories(h, p_.id); }
  std::vector<WallHistory> wall_histories() const { return contacts_.wall_histories(p_.id); }
  void set_wall_histories(const std::vector<WallHistory>& h) { contacts_.set_wall_histories(h, p_.id); }
  /// Forces an immediate neighbour rebuild (optionally with reordering). For tests.
  void rebuild_neighbours(bool reorder) { neighbour_build(reorder); }
  /// Sets a particle's velocity and angular velocity (by persistent id); the energy-growth
  /// check takes the new state as its reference.
  void set_velocity(std::uint32_t id, const VecD<D>& v, const std::array<double, R>& w);

  /// Everything that determines the rest of the trajectory, owner by owner, in the simulator's
  /// own slot order: v(name, field) for each field, a std::vector or a trivially copyable value
  /// (bool included). Loading it with load() into a World built from the same spec continues
  /// bitwise as if uninterrupted (with any thread count).
  template <class V>
  void save(V& v) const {
    visit_state(*this, v);
  }
  /// Reads the fields save() wrote (v fills each one), then checks that they fit this world
  /// (particle count, ids, walls, list) and throws ParameterError naming what does not.
  template <class V>
  void load(V& v) {
    const auto by_id = constants_by_id();
    visit_state(*this, v);
    after_load(by_id);
  }

  /// Contacts of one particle now (particle and wall contacts) and the sum of their forces
  /// (the particle's total force minus gravity and background damping), N.
  struct ParticleContacts {
    int count = 0;
    double fx = 0, fy = 0;
  };
  ParticleContacts contacts_of(std::uint32_t id) const;

  /// Sets every velocity and angular velocity to zero (the energy reference is reset).
  void zero_velocities();
  /// Re-evaluates the forces of the current state without advancing any history (e.g. after
  /// set_pair_histories) and records its contacts; resets the energy reference.
  void refresh_forces();

  /// Changes a material's density and updates every particle's mass and inertia.
  void set_density(int material, double rho);

 private:
  template <class Self, class V>
  static void visit_state(Self& s, V& v) {
    v("clock.step", s.step_);
    v("clock.time", s.time_);
    s.p_.visit_state(v);
    v("forces", s.forces_);
    s.contacts_.visit_state(v);
    v("energy.reference", s.energy_ref_);
    v("energy.potential_zero", s.pe_ref_height_);
    v("energy.reference_set", s.energy_ref_set_);
    if (s.cfg_.sleep.enabled) {  // only then: files of worlds without sleeping are unchanged
      v("sleep.asleep", s.asleep_);
      v("sleep.quiet", s.quiet_);
      v("sleep.awake_steps", s.awake_steps_);
    }
  }
  struct Constants {
    std::vector<std::uint8_t> type;
    std::vector<T> radius, mass, inv_mass, inv_inertia;
  };
  Constants constants_by_id() const;
  void after_load(const Constants& by_id);

  // set-up (world_setup.cpp)
  void validate_and_build(const WorldSpec<D>& spec);
  void build_coeffs();
  void choose_time_step();

  // the stages, in the order of kStageOrder (stage.h)
  void stage_integrate();
  void stage_neighbours();
  void stage_forces();
  void stage_contacts();
  void stage_walls();
  void stage_integrate2();
  void stage_record();
  using StageFn = void (World::*)();
  static constexpr std::array<StageFn, kNumStages> kStageFns = {
      &World::stage_integrate, &World::stage_neighbours, &World::stage_forces, &World::stage_contacts,
      &World::stage_walls,     &World::stage_integrate2, &World::stage_record};

  void compute_forces(T dt_hist, bool record);  // forces, contacts and walls outside a step
  void update_sleep();                          // the frozen far field's decisions (SleepConfig)
  ForceInput<T> force_input() const;
  void collect_records();
  void neighbour_build(bool reorder);
  void permute_slots(const std::vector<std::uint32_t>& old_of_new);
  void refresh_kernel_view();  // hot_ from the state, with v as the velocity

  // diagnostics (diagnostics.cpp)
  void check_overlap_failure();
  void check_finite();
  void check_energy();
  [[noreturn]] void fail(const std::string& kind, std::size_t slot, const std::string& msg) const;

  SimConfig<D> cfg_;
  std::vector<Material> materials_;
  int nmat_ = 0;
  std::vector<PairCoeffs<T>> coeffs_;  // [nmat * nmat]
  std::vector<Wall<D>> walls_;
  Particles<D, T> p_;
  std::vector<KernelParticle<T>> hot_;  // kernel view of the particles, [N]
  std::vector<ForceAcc<T>> forces_;     // forces of the last evaluation, [N]
  T gravity_[2] = {};                   // m/s^2

  double dt_ = 0, time_ = 0;
  std::int64_t step_ = 0;
  StepLimits limits_;

  NeighbourSearch<T> search_;
  ContactList<D, T> contacts_;
  ForceScratch<T> scratch_;
  T max_disp2_ = 0;  // largest squared displacement since the last build, m^2

  // the step being computed
  T dt_hist_ = 0;
  bool record_ = false;
  bool frictionless_ = false;  // the frictionless kernels and no spin (SimConfig::skip_frictionless)
  bool over_ = false;          // an overlap beyond the limit was seen by a kernel

  double energy_ref_ = 0;
  double pe_ref_height_ = 0;
  bool energy_ref_set_ = false;

  StageTimes times_;
  std::vector<std::uint8_t> asleep_;  // [N] frozen far field: 1 = asleep (empty when off)
  std::vector<std::uint16_t> quiet_;  // [N] consecutive quiet checks
  double awake_steps_ = 0;            // particle-steps integrated (frozen far field only)
  std::vector<ContactRecord<T>> records_;
  std::vector<std::array<double, D>> wall_force_;  // force on each wall in the last step, N
};

extern template class World<2, double>;
extern template class World<2, float>;

}  // namespace qs
