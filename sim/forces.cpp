#include "sim/forces.h"

#include <algorithm>
#include <cmath>
#include <type_traits>

namespace qs {

namespace {

// Calls f(Normal{}, integral_constant<bool, rolling>{}) for the configured law.
template <class T, class F>
decltype(auto) dispatch(NormalLaw law, bool rolling, F&& f) {
  if (law == NormalLaw::hertz)
    return rolling ? f(HertzNormal<T>{}, std::true_type{}) : f(HertzNormal<T>{}, std::false_type{});
  return rolling ? f(LinearNormal<T>{}, std::true_type{}) : f(LinearNormal<T>{}, std::false_type{});
}

// One pair-list entry: evaluates the contact, advances its history; false when not touching.
template <class T, class Normal, bool kRolling>
inline bool pair_entry(const KernelParticle<T>& pi, const KernelParticle<T>& pj, const PairCoeffs<T>& c, T dt_hist,
                       T ovl_frac, T& xi_hist, T& xi_r_hist, T& Fx, T& Fy, T& ti, T& tj, T& fn, T& ft, bool& over) {
  const T dx = pi.x - pj.x, dy = pi.y - pj.y;
  const T ri = pi.r, rj = pj.r, rs = ri + rj;
  const T r2 = dx * dx + dy * dy;
  if (r2 >= rs * rs) {
    xi_hist = 0;
    if constexpr (kRolling) xi_r_hist = 0;
    return false;
  }
  // geometry: n from j to i, t = perp(n)
  const T r = std::sqrt(r2);
  const T inv_r = T(1) / r;
  const T nx = dx * inv_r, ny = dy * inv_r;
  const T delta = rs - r;
  over |= delta > ovl_frac * std::min(ri, rj);
  const T Reff = ri * rj / rs;
  const T meff = T(1) / (pi.im + pj.im);
  const T dvx = pi.vx - pj.vx, dvy = pi.vy - pj.vy;
  const T vn = dvx * nx + dvy * ny;
  const T vt = -dvx * ny + dvy * nx - (pi.w * ri + pj.w * rj);
  const T vr = kRolling ? Reff * (pi.w - pj.w) : T(0);
  const ContactForce<T> cf =
      contact_force<T, Normal, kRolling>(c, Reff, meff, delta, vn, vt, vr, dt_hist, xi_hist, xi_r_hist);
  Fx = cf.fn * nx - cf.ft * ny;
  Fy = cf.fn * ny + cf.ft * nx;
  ti = -ri * cf.ft + (kRolling ? Reff * cf.fr : T(0));
  tj = -rj * cf.ft - (kRolling ? Reff * cf.fr : T(0));
  fn = cf.fn;
  ft = cf.ft;
  return true;
}

// One thread: row sums on i, immediate updates on j.
template <class T, class Normal, bool kRolling, bool kRecord, bool kSleep>
bool pair_serial(const ForceInput<T>& in, ContactList<2, T>& cl, ForceScratch<T>& s) {
  const std::uint8_t* __restrict Z = in.asleep;
  const KernelParticle<T>* __restrict H = in.hot;
  ForceAcc<T>* __restrict A = in.acc;
  const std::uint32_t* __restrict nbj = cl.partner().data();
  const std::uint32_t* __restrict nbs = cl.start().data();
  T* __restrict hxi = cl.pair_history().tangential.data();
  T* __restrict hxi_r = kRolling ? cl.pair_history().rolling.data() : nullptr;
  T xi_r_dummy = 0;
  bool over = false;
  for (std::size_t i = 0; i < in.n; ++i) {
    const KernelParticle<T> pi = H[i];
    const PairCoeffs<T>* crow = in.coeffs + pi.type * in.nmat;
    T fxi = 0, fyi = 0, tqi = 0;
    for (std::uint32_t k = nbs[i]; k < nbs[i + 1]; ++k) {
      const std::uint32_t j = nbj[k];
      if constexpr (kSleep)
        if (Z[i] && Z[j]) continue;
      const KernelParticle<T>& pj = H[j];
      T Fx, Fy, ti, tj, fn, ft;
      if (!pair_entry<T, Normal, kRolling>(pi, pj, crow[pj.type], in.dt_hist, in.ovl_frac, hxi[k],
                                           kRolling ? hxi_r[k] : xi_r_dummy, Fx, Fy, ti, tj, fn, ft, over))
        continue;
      fxi += Fx;
      fyi += Fy;
      tqi += ti;
      ForceAcc<T>& aj = A[j];
      aj.fx -= Fx;
      aj.fy -= Fy;
      aj.tq += tj;
      if constexpr (kRecord) {
        s.fn[k] = fn;
        s.ft[k] = ft;
      }
    }
    A[i].fx += fxi;
    A[i].fy += fyi;
    A[i].tq += tqi;
  }
  return over;
}

// Several threads: per-entry slots and row sums in parallel, then a gather per particle in the
// one-thread kernel's order.
template <class T, class Normal, bool kRolling, bool kRecord, bool kSleep>
bool pair_threaded(const ForceInput<T>& in, ContactList<2, T>& cl, ForceScratch<T>& s) {
  const std::uint8_t* __restrict Z = in.asleep;
  const std::size_t n = in.n;
  s.partner.resize(cl.num_pairs());
  s.row.resize(n);
  const KernelParticle<T>* __restrict H = in.hot;
  const std::uint32_t* __restrict nbj = cl.partner().data();
  const std::uint32_t* __restrict nbs = cl.start().data();
  T* __restrict hxi = cl.pair_history().tangential.data();
  T* __restrict hxi_r = kRolling ? cl.pair_history().rolling.data() : nullptr;
  PartnerForce<T>* __restrict P = s.partner.data();
  ForceAcc<T>* __restrict Rw = s.row.data();
  bool over = false;
  const long nl = static_cast<long>(n);
#pragma omp parallel for schedule(static) num_threads(in.threads) reduction(|| : over)
  for (long il = 0; il < nl; ++il) {
    const std::size_t i = static_cast<std::size_t>(il);
    const KernelParticle<T> pi = H[i];
    const PairCoeffs<T>* crow = in.coeffs + pi.type * in.nmat;
    T fxi = 0, fyi = 0, tqi = 0;
    T xi_r_dummy = 0;
    bool ov = false;
    for (std::uint32_t k = nbs[i]; k < nbs[i + 1]; ++k) {
      const std::uint32_t j = nbj[k];
      T Fx, Fy, ti, tj, fn, ft;
      if constexpr (kSleep)
        if (Z[i] && Z[j]) {
          P[k] = {T(0), T(0), -T(0), T(0)};
          continue;
        }
      if (!pair_entry<T, Normal, kRolling>(pi, H[j], crow[H[j].type], in.dt_hist, in.ovl_frac, hxi[k],
                                           kRolling ? hxi_r[k] : xi_r_dummy, Fx, Fy, ti, tj, fn, ft, ov)) {
        P[k] = {T(0), T(0), -T(0), T(0)};
        continue;
      }
      fxi += Fx;
      fyi += Fy;
      tqi += ti;
      P[k] = {Fx, Fy, tj, T(0)};
      if constexpr (kRecord) {
        s.fn[k] = fn;
        s.ft[k] = ft;
      }
    }
    Rw[i] = {fxi, fyi, tqi, T(0)};
    over = over || ov;
  }
  const std::uint32_t* __restrict rs = cl.rev_start().data();
  const std::uint32_t* __restrict re = cl.rev_entry().data();
  const std::uint32_t* __restrict rr = cl.rev_row().data();
  ForceAcc<T>* __restrict A = in.acc;
#pragma omp parallel for schedule(static) num_threads(in.threads)
  for (long al = 0; al < nl; ++al) {
    const std::uint32_t a = static_cast<std::uint32_t>(al);
    T fx = A[a].fx, fy = A[a].fy, tq = A[a].tq;
    std::uint32_t q = rs[a];
    const std::uint32_t q_end = rs[a + 1];
    for (; q < q_end && rr[q] < a; ++q) {
      const PartnerForce<T>& f = P[re[q]];
      fx -= f.fx;
      fy -= f.fy;
      tq += f.tj;
    }
    fx += Rw[a].fx;
    fy += Rw[a].fy;
    tq += Rw[a].tq;
    for (; q < q_end; ++q) {
      const PartnerForce<T>& f = P[re[q]];
      fx -= f.fx;
      fy -= f.fy;
      tq += f.tj;
    }
    A[a].fx = fx;
    A[a].fy = fy;
    A[a].tq = tq;
  }
  return over;
}

}  // namespace

template <class T>
void body_forces(const ForceInput<T>& in, const T* mass, const T gravity[2], T damping) {
  const long nl = static_cast<long>(in.n);
  const T c = damping, gx = gravity[0], gy = gravity[1];
  const T* __restrict m = mass;
  const KernelParticle<T>* __restrict h = in.hot;
  ForceAcc<T>* __restrict a = in.acc;
  if (c > 0) {
#pragma omp parallel for schedule(static) num_threads(in.threads) if (in.threads > 1)
    for (long i = 0; i < nl; ++i) a[i] = {m[i] * (gx - c * h[i].vx), m[i] * (gy - c * h[i].vy), T(0), T(0)};
  } else {
#pragma omp parallel for schedule(static) num_threads(in.threads) if (in.threads > 1)
    for (long i = 0; i < nl; ++i) a[i] = {m[i] * gx, m[i] * gy, T(0), T(0)};
  }
}

template <class T>
bool pair_forces(const ForceInput<T>& in, ContactList<2, T>& cl, ForceScratch<T>& s) {
  if (in.record) {
    s.fn.resize(cl.num_pairs());
    s.ft.resize(cl.num_pairs());
  }
  return dispatch<T>(in.law, in.rolling, [&](auto normal, auto rolling) {
    using Normal = decltype(normal);
    constexpr bool kRolling = decltype(rolling)::value;
    // a recorded step evaluates every contact (the records are complete; the forces between
    // sleeping particles do not change, so this changes nothing else)
    if (in.asleep && !in.record) {
      if (in.threads > 1) return pair_threaded<T, Normal, kRolling, false, true>(in, cl, s);
      return pair_serial<T, Normal, kRolling, false, true>(in, cl, s);
    }
    if (in.threads > 1)
      return in.record ? pair_threaded<T, Normal, kRolling, true, false>(in, cl, s)
                       : pair_threaded<T, Normal, kRolling, false, false>(in, cl, s);
    return in.record ? pair_serial<T, Normal, kRolling, true, false>(in, cl, s)
                     : pair_serial<T, Normal, kRolling, false, false>(in, cl, s);
  });
}

template <class T>
bool wall_forces(const ForceInput<T>& in, ContactList<2, T>& cl, const std::vector<Wall<2>>& walls, const T* mass,
                 std::vector<VecD<2>>& wall_force, ForceScratch<T>& s) {
  const std::size_t nw = walls.size();
  if (in.record) {
    s.wall_fn.resize(in.n * nw);
    s.wall_ft.resize(in.n * nw);
  }
  for (auto& wf : wall_force) wf.fill(0.0);
  T* hxi = cl.wall_history().tangential.data();
  T* hxi_r = cl.wall_history().rolling.data();
  return dispatch<T>(in.law, in.rolling, [&](auto normal, auto rolling) {
    using Normal = decltype(normal);
    constexpr bool kRolling = decltype(rolling)::value;
    bool over = false;
    for (const std::uint32_t packed : cl.near_wall()) {
      const std::size_t i = packed / nw, k = packed % nw;
      if (in.asleep && !in.record && in.asleep[i]) continue;  // a sleeping particle's wall contact is static
      const Wall<2>& w = walls[k];
      const T nx = static_cast<T>(w.normal[0]), ny = static_cast<T>(w.normal[1]);
      const KernelParticle<T>& h = in.hot[i];
      const T ri = h.r;
      const T delta = ri - w.distance(h.x, h.y);
      if (delta <= 0) {
        hxi[packed] = 0;
        if constexpr (kRolling) hxi_r[packed] = 0;
        continue;
      }
      over |= delta > in.ovl_frac * ri;
      const T vn = h.vx * nx + h.vy * ny;
      const T vt = -h.vx * ny + h.vy * nx - h.w * ri;
      const T vr = kRolling ? ri * h.w : T(0);
      T xi_r_dummy = 0;
      T& xi_r = kRolling ? hxi_r[packed] : xi_r_dummy;
      const ContactForce<T> cf = contact_force<T, Normal, kRolling>(
          in.coeffs[h.type * in.nmat + w.material], ri, mass[i], delta, vn, vt, vr, in.dt_hist, hxi[packed], xi_r);
      const T Fx = cf.fn * nx - cf.ft * ny, Fy = cf.fn * ny + cf.ft * nx;
      in.acc[i].fx += Fx;
      in.acc[i].fy += Fy;
      in.acc[i].tq += -ri * cf.ft + (kRolling ? ri * cf.fr : T(0));
      wall_force[k][0] -= Fx;
      wall_force[k][1] -= Fy;
      if (in.record) {
        s.wall_fn[packed] = cf.fn;
        s.wall_ft[packed] = cf.ft;
      }
    }
    return over;
  });
}

#define QS_FORCES(T)                                                                                            \
  template void body_forces<T>(const ForceInput<T>&, const T*, const T[2], T);                                  \
  template bool pair_forces<T>(const ForceInput<T>&, ContactList<2, T>&, ForceScratch<T>&);                     \
  template bool wall_forces<T>(const ForceInput<T>&, ContactList<2, T>&, const std::vector<Wall<2>>&, const T*, \
                               std::vector<VecD<2>>&, ForceScratch<T>&);
QS_FORCES(double)
QS_FORCES(float)

}  // namespace qs
