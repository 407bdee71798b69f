#pragma once
// The DEM world: particles, walls, contacts and the time step.
//
// Design note. A World is built once from a WorldSpec (materials, particles, walls, options);
// everything is validated there and refused with a ParameterError naming the parameter and its
// allowed range. A step is a fixed list of named, timed stages:
//
//   integrate   half kick v += dt/2 a, drift x += dt v (velocity Verlet, second order)
//   neighbours  rebuild the Verlet list when a particle moved more than skin/2 since the last
//               build; from time to time reorder particle slots by cell; carry contact history
//   forces      body forces: gravity and optional background viscous damping
//   contacts    particle-particle contact forces over the half neighbour list
//   walls       particle-wall contact forces over the near-wall list
//   integrate   half kick v += dt/2 a
//   record      failure checks (non-finite, energy growth); frame recording on request
//
// Contact forces use the half-step velocity (as LAMMPS' and LIGGGHTS' velocity Verlet do).
// One thread, a fixed iteration order: the same spec gives bitwise the same trajectory.
// Kernels are written for D = 2; the layout and the types are generic in D and T.

#include <array>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "sim/contact_laws.h"
#include "sim/core.h"
#include "sim/material.h"
#include "sim/particles.h"
#include "sim/timestep.h"

namespace qs {

template <int D>
using VecD = std::array<double, D>;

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
  double linear_kt_ratio = 2.0 / 7.0;     // k_t / k_n for the linear law
  double linear_kn = 0.0;                 // N/m; 0 = matched to the Hertz duration at linear_v_ref
  double linear_v_ref = 1.0;              // m/s
  double background_damping = 0.0;        // F -= c m v, 1/s (bed settling)
  double max_overlap_fraction = 0.05;     // of the smaller radius; beyond it the run stops
  int reorder_every = 10;                 // neighbour builds between reorders; 0 = never
  int energy_check_every = 1000;          // steps between energy-growth checks; 0 = off
  double energy_growth_tolerance = 0.02;  // relative growth of total energy that stops the run
  double large_radius_factor = 2.0;       // r > factor * median radius: searched outside the cells
};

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

/// Energies in J. `tangential` is the energy in the tangential springs: with the slip
/// rule (the spring alone is truncated to the Coulomb cap when the contact slides) it is not a true
/// potential energy, so the energy-growth check leaves it out (conserved()).
struct EnergyReport {
  double kinetic = 0, rotational = 0, gravitational = 0, elastic = 0, tangential = 0;
  double conserved() const { return kinetic + rotational + gravitational + elastic; }
  double total() const { return conserved() + tangential; }
};

inline constexpr int kNumStages = 7;
inline constexpr std::array<const char*, kNumStages> kStageNames = {"integrate", "neighbours", "forces", "contacts",
                                                                    "walls",     "integrate2", "record"};

struct StageTimes {
  std::array<double, kNumStages> seconds{};  // accumulated wall time per stage
  double total() const {
    double s = 0;
    for (double x : seconds) s += x;
    return s;
  }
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
  double time() const { return time_; }
  std::int64_t step_count() const { return step_; }
  double dt() const { return dt_; }
  const StepLimits& limits() const { return limits_; }
  std::size_t slot_of(std::uint32_t id) const;  // current slot of a persistent id

  // diagnostics
  EnergyReport energy() const;
  void reset_energy_reference();
  const StageTimes& stage_times() const { return times_; }
  std::int64_t neighbour_builds() const { return builds_; }
  std::size_t neighbour_pairs() const { return nb_j_.size(); }
  std::size_t contact_count() const;  // overlapping pairs + wall contacts, now
  const std::vector<ContactRecord<T>>& recorded_contacts() const { return records_; }
  /// Force and torque on each slot in the last force evaluation, [N].
  const std::vector<ForceAcc<T>>& forces() const { return acc_; }
  const std::vector<std::array<double, D>>& wall_forces() const { return wall_force_; }
  const PairCoeffs<T>& coeffs(int mi, int mj) const { return coeffs_[mi * nmat_ + mj]; }
  const std::vector<Material>& materials() const { return materials_; }
  std::size_t num_walls() const { return walls_.size(); }

  struct PairHistory {
    std::uint32_t id_a, id_b;  // id_a < id_b
    T xi, psi;                 // tangential and rolling history (psi oriented from id_a to id_b)
    bool operator==(const PairHistory&) const = default;
  };
  /// Every non-zero pair history, sorted by (id_a, id_b).
  std::vector<PairHistory> pair_histories() const;
  /// Tangential history of the pair (id_a, id_b), 0 when not in the list. For tests.
  T pair_history(std::uint32_t id_a, std::uint32_t id_b) const;
  /// Forces an immediate neighbour rebuild (optionally with reordering). For tests.
  void rebuild_neighbours(bool reorder);
  /// Sets a particle's velocity and angular velocity (by persistent id); the energy-growth
  /// check takes the new state as its reference.
  void set_velocity(std::uint32_t id, const VecD<D>& v, const std::array<double, R>& w);
  /// Everything that determines the rest of the trajectory, in the simulator's own slot order:
  /// restoring it into a World built from the same spec continues bitwise as if uninterrupted.
  struct State {
    std::int64_t step = 0;
    double time = 0;
    std::vector<std::uint32_t> id;
    std::array<std::vector<T>, D> x, v, x_build;
    std::array<std::vector<T>, R> w;
    std::vector<ForceAcc<T>> acc;
    std::vector<std::uint32_t> nb_start, nb_j, near_wall;
    std::vector<T> hist_xi, hist_psi, wall_xi, wall_psi;
    std::int64_t builds = 0;
    double energy_ref = 0, pe_ref_height = 0;
    bool energy_ref_set = false;
  };
  State save_state() const;
  /// Throws ParameterError if the state does not fit this world (particle count, walls).
  void load_state(const State& s);

  /// Sets the contact history of pairs (by persistent ids) that are in the neighbour list now;
  /// pairs not in the list are ignored. Used to restore a saved bed.
  void set_pair_histories(const std::vector<PairHistory>& h);
  struct WallHistory {
    std::uint32_t id, wall;
    T xi, psi;
  };
  std::vector<WallHistory> wall_histories() const;
  void set_wall_histories(const std::vector<WallHistory>& h);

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
  struct Wall {
    VecD<D> point, normal;
    int material;
    std::string name;
  };

  void validate_and_build(const WorldSpec<D>& spec);
  void build_coeffs();
  void choose_time_step();
  void compute_forces(T dt_hist, bool record);
  void body_forces();
  template <class Normal, bool kRolling, bool kRecord>
  void pair_kernel(T dt_hist);
  template <class Normal, bool kRolling, bool kRecord>
  void wall_kernel(T dt_hist);
  void contacts_and_walls(T dt_hist, bool record);
  void neighbour_build(bool reorder);
  void check_overlap_failure();
  void check_energy();
  [[noreturn]] void fail(const std::string& kind, std::size_t slot, const std::string& msg) const;

  SimConfig<D> cfg_;
  std::vector<Material> materials_;
  int nmat_ = 0;
  std::vector<PairCoeffs<T>> coeffs_;  // [nmat * nmat]
  std::vector<Wall> walls_;
  Particles<D, T> p_;
  std::vector<KernelParticle<T>> hot_;  // kernel view of the particles, [N]
  std::vector<ForceAcc<T>> acc_;        // forces of the last evaluation, [N]
  std::vector<T> gravity_;              // [D]
  void refresh_kernel_view();           // hot_ from the state, with v as the predicted velocity

  double dt_ = 0, time_ = 0;
  std::int64_t step_ = 0;
  StepLimits limits_;

  // neighbour list: half list in CSR form; row i holds partners j of slot i
  std::vector<std::uint32_t> nb_start_;   // [N+1]
  std::vector<std::uint32_t> nb_j_;       // [pairs]
  std::vector<T> hist_xi_;                // tangential history per list entry, m [pairs]
  std::vector<T> hist_psi_;               // rolling history per list entry, m [pairs] (rolling only)
  std::vector<std::uint32_t> near_wall_;  // (slot, wall) pairs packed as slot * nwalls + wall
  std::vector<T> wall_xi_, wall_psi_;     // wall history [N * nwalls], indexed slot * nwalls + wall
  std::vector<std::uint8_t> large_;       // [N] 1 if searched outside the cell grid
  T r_small_max_ = 0;
  T max_disp2_ = 0;  // largest squared displacement since the last build
  std::int64_t builds_ = 0;
  std::vector<std::uint32_t> cell_of_, cell_start_, cell_list_;  // scratch

  // failure bookkeeping filled by the kernels
  T worst_overlap_ = 0;
  std::int64_t worst_i_ = -1, worst_j_ = -1;
  bool worst_is_wall_ = false;

  double energy_ref_ = 0;
  double pe_ref_height_ = 0;
  bool energy_ref_set_ = false;

  StageTimes times_;
  std::vector<ContactRecord<T>> records_;
  std::vector<std::array<double, D>> wall_force_;  // force on each wall in the last step, N
};

extern template class World<2, double>;
extern template class World<2, float>;

}  // namespace qs
