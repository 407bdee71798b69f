#pragma once
// Force kernels: body forces, particle-particle and particle-wall contact forces.
//
// Design note. The kernels read the packed kernel view of the particles (KernelParticle: the
// position after the drift, the predicted velocity v(t + dt) = v(t + dt/2) + dt/2 a(t)), the
// contact list and its history, and add forces and torques into ForceAcc [N]. Each contact is
// evaluated by contact_force() (contact_laws.h), which advances that contact's history by
// dt_hist (0 when the forces are only re-evaluated). The one-thread pair kernel adds the force
// of pair (i, j) to row i's sum and subtracts it from j at once. With more threads, each pair's
// force goes into its own slot (rows split among the threads), and then every particle gathers
// its slots in the order the one-thread kernel applies them (the rows i < a where it is the
// partner, its own row sum, the rows i > a; the ContactList's reverse index gives them in row
// order), so the sums, and therefore the trajectory, are bitwise the same for any thread count.
// No force is computed twice. With AVX2 (double) the entries are evaluated four at a time and
// applied in the same order (pair_lanes.h), with the same bits. The wall kernel runs on one thread (few contacts) and
// also sums the force on each wall.

#include <cstdint>
#include <vector>

#include "sim/contact_laws.h"
#include "sim/contacts.h"
#include "sim/particles.h"

namespace qs {

/// Force of one pair-list entry on the partner side: -(fx, fy) is added to the partner's force,
/// tj to its torque. An entry without contact holds (+0, +0, -0): subtracting +0 and adding -0
/// leave every value bitwise unchanged, as skipping it does.
template <class T>
struct alignas(4 * sizeof(T)) PartnerForce {
  T fx, fy, tj, pad;
};

/// Scratch of the kernels that lives between steps (sized on demand).
template <class T>
struct ForceScratch {
  std::vector<PartnerForce<T>> partner;  // [pairs], threaded pair kernel
  std::vector<ForceAcc<T>> row;          // [N] row sums (force and torque on i), threaded pair kernel
  std::vector<T> fn, ft;                 // [pairs] normal and tangential force, N, of a recorded step
  std::vector<T> wall_fn, wall_ft;       // [N * nwalls], N, of a recorded step
};

template <class T>
struct ForceInput {
  const KernelParticle<T>* hot;  // [N]
  ForceAcc<T>* acc;              // [N]
  std::size_t n;
  const PairCoeffs<T>* coeffs;  // [nmat * nmat]
  int nmat;
  NormalLaw law;
  bool rolling;
  T dt_hist;   // history increment time, s (0: re-evaluate only)
  T ovl_frac;  // overlap / smaller radius beyond which the run fails
  int threads;
  bool record;  // keep fn, ft per contact in the scratch
  // frozen far field: [N], non-zero = asleep; pairs of two sleeping particles and walls of a
  // sleeping particle are skipped (their history kept). nullptr = nothing sleeps.
  const std::uint8_t* asleep = nullptr;
  // every mu and mu_roll is 0 (and the World may skip): the kernels use Frictionless<Normal>
  // (contact_laws.h), so no tangential force, torque or history is computed
  bool frictionless = false;
};

/// The pair kernel evaluates four contacts at a time (pair_lanes.h: AVX2, double, bitwise the
/// scalar kernel's results) when the CPU has AVX2, unless QS_KERNEL=scalar is set in the
/// environment or force_scalar_kernels(true) was called (tests, benchmarks).
bool lane_kernel_available();
void force_scalar_kernels(bool scalar);
/// "avx2 lanes" or "scalar": the pair kernel a double World steps with.
const char* pair_kernel_name();

/// acc = m g - c m v (c: background damping, 1/s).
template <class T>
void body_forces(const ForceInput<T>& in, const T* mass, const T gravity[2], T damping);

/// Pair contact forces added to acc. Returns true when an overlap beyond ovl_frac was seen (the
/// caller names the worst one: diagnostics.h).
template <class T>
bool pair_forces(const ForceInput<T>& in, ContactList<2, T>& cl, ForceScratch<T>& scratch);

/// Wall contact forces added to acc; wall_force[k] = force on wall k, N. Returns true as above.
template <class T>
bool wall_forces(const ForceInput<T>& in, ContactList<2, T>& cl, const std::vector<Wall<2>>& walls, const T* mass,
                 std::vector<VecD<2>>& wall_force, ForceScratch<T>& scratch);

}  // namespace qs
