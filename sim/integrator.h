#pragma once
// Velocity Verlet (kick-drift-kick), second order, per particle.
//
// Design note: step n -> n+1 with a(t) from the previous force evaluation:
//   kick_drift:  v(t + dt/2) = v(t) + dt/2 a(t);  x(t + dt) = x(t) + dt v(t + dt/2)
//   (forces at x(t + dt), with the predicted velocity v(t + dt/2) + dt/2 a(t) as the contact
//    laws' velocity, as in the kernels' view written here)
//   kick:        v(t + dt) = v(t + dt/2) + dt/2 a(t + dt)
// Every particle is independent, so the loops are split among threads without changing a bit.

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "sim/particles.h"

namespace qs {

/// First half kick and drift; writes the kernels' view (new position, predicted velocity).
/// Returns the largest squared displacement since the last neighbour build, m^2. With kSleep,
/// particles with asleep[i] != 0 (the frozen far field, World) are skipped: they keep their
/// position and zero velocity, and so does their kernel view. Without kRotation (a frictionless
/// scene: no torque ever acts) the spin is left as it is.
template <class T, bool kSleep = false, bool kRotation = true>
T kick_drift(Particles<2, T>& p, const ForceAcc<T>* forces, KernelParticle<T>* hot, T dt, int threads,
             const std::uint8_t* asleep = nullptr) {
  const T half = T(0.5) * dt;
  T* __restrict X = p.x[0].data();
  T* __restrict Y = p.x[1].data();
  T* __restrict VX = p.v[0].data();
  T* __restrict VY = p.v[1].data();
  T* __restrict W = p.w[0].data();
  const ForceAcc<T>* __restrict A = forces;
  const T* __restrict IM = p.inv_mass.data();
  const T* __restrict II = p.inv_inertia.data();
  const T* __restrict XB = p.x_build[0].data();
  const T* __restrict YB = p.x_build[1].data();
  KernelParticle<T>* __restrict H = hot;
  const long n = static_cast<long>(p.size());
  T md2 = 0;
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1) reduction(max : md2)
  for (long i = 0; i < n; ++i) {
    if constexpr (kSleep)
      if (asleep[i]) continue;
    const T ax = half * A[i].fx * IM[i], ay = half * A[i].fy * IM[i];
    VX[i] += ax;
    VY[i] += ay;
    if constexpr (kRotation) {
      const T aw = half * A[i].tq * II[i];
      W[i] += aw;
      H[i].w = W[i] + aw;
    }
    X[i] += dt * VX[i];
    Y[i] += dt * VY[i];
    H[i].x = X[i];
    H[i].y = Y[i];
    H[i].vx = VX[i] + ax;
    H[i].vy = VY[i] + ay;
    const T ex = X[i] - XB[i], ey = Y[i] - YB[i];
    md2 = std::max(md2, ex * ex + ey * ey);
  }
  return md2;
}

/// Second half kick. Returns false when a velocity became non-finite (NaN or inf). kSleep and
/// kRotation as above.
template <class T, bool kSleep = false, bool kRotation = true>
bool kick(Particles<2, T>& p, const ForceAcc<T>* forces, T dt, int threads, const std::uint8_t* asleep = nullptr) {
  const T half = T(0.5) * dt;
  T* __restrict VX = p.v[0].data();
  T* __restrict VY = p.v[1].data();
  T* __restrict W = p.w[0].data();
  const ForceAcc<T>* __restrict A = forces;
  const T* __restrict IM = p.inv_mass.data();
  const T* __restrict II = p.inv_inertia.data();
  const long n = static_cast<long>(p.size());
  T sum = 0;  // a sum of +-0 terms, NaN if any velocity is not finite (in any order)
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1) reduction(+ : sum)
  for (long i = 0; i < n; ++i) {
    if constexpr (kSleep)
      if (asleep[i]) continue;
    VX[i] += half * A[i].fx * IM[i];
    VY[i] += half * A[i].fy * IM[i];
    if constexpr (kRotation) W[i] += half * A[i].tq * II[i];
    sum += VX[i] * T(0) + VY[i] * T(0) + W[i] * T(0);
  }
  return std::isfinite(sum);
}

/// The kernels' view of the particles from the state (velocities as they are).
template <class T>
void fill_kernel_view(const Particles<2, T>& p, std::vector<KernelParticle<T>>& hot) {
  hot.resize(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    hot[i] = {p.x[0][i], p.x[1][i], p.v[0][i], p.v[1][i], p.w[0][i], p.radius[i], p.inv_mass[i], p.type[i]};
}

}  // namespace qs
