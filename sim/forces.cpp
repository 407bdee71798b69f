#include "sim/forces.h"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <type_traits>

#include "sim/pair_lanes.h"

namespace qs {

namespace {

// QS_KERNEL=scalar in the environment (or force_scalar_kernels) turns the lane kernel off.
std::atomic<int> g_scalar_forced{-1};  // -1: not decided yet

bool use_lanes() {
  int forced = g_scalar_forced.load(std::memory_order_relaxed);
  if (forced < 0) {
    const char* e = std::getenv("QS_KERNEL");
    forced = e && std::strcmp(e, "scalar") == 0;
    g_scalar_forced.store(forced, std::memory_order_relaxed);
  }
  return !forced && lanes::cpu_has_lanes();
}

// Calls f(Normal{}, integral_constant<bool, rolling>{}) for the configured law; Frictionless<law>
// (no rolling) when every friction coefficient is 0.
template <class T, class F>
decltype(auto) dispatch(NormalLaw law, bool rolling, bool frictionless, F&& f) {
  if (frictionless)
    return law == NormalLaw::hertz ? f(Frictionless<HertzNormal<T>>{}, std::false_type{})
                                   : f(Frictionless<LinearNormal<T>>{}, std::false_type{});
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
  const T vt = frictionless_v<Normal> ? T(0) : -dvx * ny + dvy * nx - (pi.w * ri + pj.w * rj);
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

// Every particle gathers its partner slots and its row sum in the one-thread kernel's order. An
// orphaned worksharing loop: called inside a parallel region it splits the particles among
// its threads (and ends with a barrier); outside one it runs them all.
template <class T>
void gather_partner_forces(const ForceInput<T>& in, const ContactList<2, T>& cl, const ForceScratch<T>& s) {
  const long nl = static_cast<long>(in.n);
  const PartnerForce<T>* __restrict P = s.partner.data();
  const ForceAcc<T>* __restrict Rw = s.row.data();
  const std::uint32_t* __restrict rs = cl.rev_start().data();
  const std::uint32_t* __restrict re = cl.rev_entry().data();
  const std::uint32_t* __restrict rr = cl.rev_row().data();
  ForceAcc<T>* __restrict A = in.acc;
#pragma omp for schedule(static)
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
#pragma omp parallel num_threads(in.threads)
  gather_partner_forces(in, cl, s);
  return over;
}

#if QS_HAVE_LANES
// Evaluates the pair-list entries of rows [i_begin, i_end) a chunk of whole rows ahead with the
// lane kernel (pair_lanes.h); rows are asked for in increasing order.
template <class Normal, bool kRolling>
struct LaneFeeder {
  const ForceInput<double>& in;
  const std::uint32_t* nbs;
  const std::uint32_t* nbj;
  double* hxi;
  double* hpsi;
  std::size_t i_end;
  lanes::ChunkForces& b;
  std::uint32_t c0 = 0, c1 = 0;  // the entries [c0, c1) are in b
  bool over = false;

  // Makes row i's entries available in b (at entry - c0); false when the row is longer than a
  // chunk: the caller evaluates it with the scalar kernel.
  bool row(std::size_t i) {
    if (nbs[i + 1] <= c1) return true;
    const std::uint32_t k0 = nbs[i];
    if (nbs[i + 1] - k0 > lanes::kChunk) return false;
    // the rows i .. r - 1 whose entries fit in the chunk (at least row i)
    const std::size_t r =
        static_cast<std::size_t>(std::upper_bound(nbs + i + 1, nbs + i_end + 1, k0 + lanes::kChunk) - nbs) - 1;
    c0 = k0;
    c1 = nbs[r];
    for (std::size_t q = i; q < r; ++q)
      for (std::uint32_t k = nbs[q]; k < nbs[q + 1]; ++k) b.row[k - c0] = static_cast<std::uint32_t>(q);
    const std::uint32_t cnt = c1 - c0, groups_end = cnt & ~std::uint32_t(3);
    over |= lanes::eval_groups<Normal, kRolling>(in.hot, nbj, in.coeffs, in.nmat, in.dt_hist, in.ovl_frac, hxi, hpsi,
                                                 c0, 0, groups_end, b);
    double psi_dummy = 0;
    for (std::uint32_t q = groups_end; q < cnt; ++q) {  // the rest one by one, as the scalar kernel
      const std::uint32_t k = c0 + q;
      const KernelParticle<double>& pi = in.hot[b.row[q]];
      const KernelParticle<double>& pj = in.hot[nbj[k]];
      double Fx = 0, Fy = 0, ti = 0, tj = 0, fn = 0, ft = 0;
      const bool touch =
          pair_entry<double, Normal, kRolling>(pi, pj, in.coeffs[pi.type * in.nmat + pj.type], in.dt_hist, in.ovl_frac,
                                               hxi[k], kRolling ? hpsi[k] : psi_dummy, Fx, Fy, ti, tj, fn, ft, over);
      lanes::put_scalar(b, q, touch, Fx, Fy, ti, tj, fn, ft);
    }
    return true;
  }

  // The scalar kernel on one long row, into the same layout (b is refilled by the next row).
  template <class Entry>
  void scalar_row(std::size_t i, Entry&& entry) {
    const KernelParticle<double>& pi = in.hot[i];
    double psi_dummy = 0;
    for (std::uint32_t k = nbs[i]; k < nbs[i + 1]; ++k) {
      const KernelParticle<double>& pj = in.hot[nbj[k]];
      double Fx = 0, Fy = 0, ti = 0, tj = 0, fn = 0, ft = 0;
      const bool touch =
          pair_entry<double, Normal, kRolling>(pi, pj, in.coeffs[pi.type * in.nmat + pj.type], in.dt_hist, in.ovl_frac,
                                               hxi[k], kRolling ? hpsi[k] : psi_dummy, Fx, Fy, ti, tj, fn, ft, over);
      lanes::put_scalar(b, 0, touch, Fx, Fy, ti, tj, fn, ft);
      entry(k, 0u);
    }
    c0 = c1 = 0;
  }
};

// pair_serial with the lane kernel: the same sums in the same order (a non-touching entry adds
// -0 and subtracts +0, pair_lanes.h).
template <class Normal, bool kRolling, bool kRecord>
bool pair_serial_lanes(const ForceInput<double>& in, ContactList<2, double>& cl, ForceScratch<double>& s) {
  ForceAcc<double>* __restrict A = in.acc;
  const std::uint32_t* __restrict nbj = cl.partner().data();
  const std::uint32_t* __restrict nbs = cl.start().data();
  auto buf = std::make_unique<lanes::ChunkForces>();
  lanes::ChunkForces& b = *buf;
  LaneFeeder<Normal, kRolling> f{
      in,   nbs, nbj, cl.pair_history().tangential.data(), kRolling ? cl.pair_history().rolling.data() : nullptr,
      in.n, b};
  for (std::size_t i = 0; i < in.n; ++i) {
    double fxi = 0, fyi = 0, tqi = 0;
    auto entry = [&](std::uint32_t k, std::uint32_t q) {
      fxi += b.fx_row[q];
      fyi += b.fy_row[q];
      tqi += b.ti_row[q];
      ForceAcc<double>& aj = A[nbj[k]];
      aj.fx -= b.fx_par[q];
      aj.fy -= b.fy_par[q];
      aj.tq += b.tj_par[q];
      if constexpr (kRecord)
        if (b.touch[q]) {
          s.fn[k] = b.fn[q];
          s.ft[k] = b.ft[q];
        }
    };
    if (f.row(i)) {
      const std::uint32_t c0 = f.c0;
      for (std::uint32_t k = nbs[i]; k < nbs[i + 1]; ++k) entry(k, k - c0);
    } else {
      f.scalar_row(i, entry);
    }
    A[i].fx += fxi;
    A[i].fy += fyi;
    A[i].tq += tqi;
  }
  return f.over;
}

// pair_threaded's first loop with the lane kernel (each thread its block of rows), then, after a
// barrier in the same parallel region, the same gather.
template <class Normal, bool kRolling, bool kRecord>
bool pair_threaded_lanes(const ForceInput<double>& in, ContactList<2, double>& cl, ForceScratch<double>& s) {
  const std::size_t n = in.n;
  s.partner.resize(cl.num_pairs());
  s.row.resize(n);
  const std::uint32_t* __restrict nbj = cl.partner().data();
  const std::uint32_t* __restrict nbs = cl.start().data();
  PartnerForce<double>* __restrict P = s.partner.data();
  ForceAcc<double>* __restrict Rw = s.row.data();
  bool over = false;
#pragma omp parallel num_threads(in.threads) reduction(|| : over)
  {
    const std::size_t nt = static_cast<std::size_t>(omp_get_num_threads()),
                      t = static_cast<std::size_t>(omp_get_thread_num());
    const std::size_t ib = n * t / nt, ie = n * (t + 1) / nt;
    auto buf = std::make_unique<lanes::ChunkForces>();
    lanes::ChunkForces& b = *buf;
    LaneFeeder<Normal, kRolling> f{
        in, nbs, nbj, cl.pair_history().tangential.data(), kRolling ? cl.pair_history().rolling.data() : nullptr,
        ie, b};
    for (std::size_t i = ib; i < ie; ++i) {
      double fxi = 0, fyi = 0, tqi = 0;
      auto entry = [&](std::uint32_t k, std::uint32_t q) {
        fxi += b.fx_row[q];
        fyi += b.fy_row[q];
        tqi += b.ti_row[q];
        P[k] = {b.fx_par[q], b.fy_par[q], b.tj_par[q], 0.0};
        if constexpr (kRecord)
          if (b.touch[q]) {
            s.fn[k] = b.fn[q];
            s.ft[k] = b.ft[q];
          }
      };
      if (f.row(i)) {
        const std::uint32_t c0 = f.c0;
        for (std::uint32_t k = nbs[i]; k < nbs[i + 1]; ++k) entry(k, k - c0);
      } else {
        f.scalar_row(i, entry);
      }
      Rw[i] = {fxi, fyi, tqi, 0.0};
    }
    over = over || f.over;
#pragma omp barrier
    gather_partner_forces(in, cl, s);  // in the same region: one wake-up of the threads fewer
  }
  return over;
}
#endif

}  // namespace

bool lane_kernel_available() { return lanes::cpu_has_lanes(); }
void force_scalar_kernels(bool scalar) { g_scalar_forced.store(scalar ? 1 : 0, std::memory_order_relaxed); }
const char* pair_kernel_name() { return use_lanes() ? "avx2 lanes" : "scalar"; }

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
  return dispatch<T>(in.law, in.rolling, in.frictionless, [&](auto normal, auto rolling) {
    using Normal = decltype(normal);
    constexpr bool kRolling = decltype(rolling)::value;
    // a recorded step evaluates every contact (the records are complete; the forces between
    // sleeping particles do not change, yet a frozen run's bits depend on which steps are
    // recorded: measured, cause not traced, docs/trade.md)
    if (in.asleep && !in.record) {
      if (in.threads > 1) return pair_threaded<T, Normal, kRolling, false, true>(in, cl, s);
      return pair_serial<T, Normal, kRolling, false, true>(in, cl, s);
    }
#if QS_HAVE_LANES
    if constexpr (std::is_same_v<T, double>) {
      if (use_lanes()) {
        if (in.threads > 1)
          return in.record ? pair_threaded_lanes<Normal, kRolling, true>(in, cl, s)
                           : pair_threaded_lanes<Normal, kRolling, false>(in, cl, s);
        return in.record ? pair_serial_lanes<Normal, kRolling, true>(in, cl, s)
                         : pair_serial_lanes<Normal, kRolling, false>(in, cl, s);
      }
    }
#endif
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
  return dispatch<T>(in.law, in.rolling, in.frictionless, [&](auto normal, auto rolling) {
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
