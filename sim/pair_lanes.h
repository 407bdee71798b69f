#pragma once
// The pair kernel four list entries at a time (AVX2, double), bitwise the same as the scalar one.
//
// Design note. The scalar kernel (forces.cpp, pair_entry) evaluates one pair-list entry after the
// other. Here a chunk of whole rows is evaluated in groups of four consecutive entries, one entry
// per lane: the two particles' kernel records are loaded and transposed, and each lane runs the
// same IEEE operations in the same order as pair_entry and contact_force (contact_laws.h):
// + - * / and sqrt are correctly rounded in both, comparisons and selects are exact, min, max,
// abs and copysign are written with the scalar code's NaN and signed-zero behaviour, and the
// build contracts no multiply-add (-ffp-contract=off; the AVX2 target does not include FMA).
// Branches become selects: a lane that does not touch stores zero history, as the scalar code
// does. The forces of the chunk go to a small buffer; the caller then applies them in the scalar
// kernel's order (row sums, partner updates), so every sum is the scalar sum. Entries that do
// not fill a group of four are evaluated by the scalar pair_entry. Only the double, non-sleeping
// kernel has lanes; the rest, and CPUs without AVX2, run the scalar kernel (forces.cpp checks the
// CPU once). Test: Simd.* (tests/test_threads.cpp) compares the two paths bit for bit.

#include <cstdint>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define QS_HAVE_LANES 1
#else
#define QS_HAVE_LANES 0
#endif

#include "sim/contact_laws.h"
#include "sim/particles.h"

namespace qs::lanes {

/// Entries of one chunk (whole rows), evaluated before they are applied.
inline constexpr std::uint32_t kChunk = 256;

/// The forces of a chunk's entries, by entry - first entry of the chunk. An entry that does not
/// touch holds -0 in the terms that are added and +0 in those that are subtracted: x + (-0) and
/// x - (+0) are x, bit for bit, for every x (also -0), so applying it changes nothing, as
/// skipping it does in the scalar kernel.
struct alignas(64) ChunkForces {
  double fx_row[kChunk], fy_row[kChunk], ti_row[kChunk];  // added to row i's sums, N, N m
  double fx_par[kChunk], fy_par[kChunk];                  // subtracted from partner j's force, N
  double tj_par[kChunk];                                  // added to partner j's torque, N m
  double fn[kChunk], ft[kChunk];                          // normal, tangential force (recorded steps), N
  std::uint32_t row[kChunk];                              // the row (slot i) of each entry
  std::uint8_t touch[kChunk];                             // 1: the entry touches
};

/// Stores one entry computed by the scalar kernel (touching or not) in the chunk's layout.
inline void put_scalar(ChunkForces& b, std::uint32_t q, bool touch, double Fx, double Fy, double ti, double tj,
                       double fn, double ft) {
  b.touch[q] = touch;
  b.fx_row[q] = touch ? Fx : -0.0;
  b.fy_row[q] = touch ? Fy : -0.0;
  b.ti_row[q] = touch ? ti : -0.0;
  b.fx_par[q] = touch ? Fx : 0.0;
  b.fy_par[q] = touch ? Fy : 0.0;
  b.tj_par[q] = touch ? tj : -0.0;
  b.fn[q] = fn;
  b.ft[q] = ft;
}

#if QS_HAVE_LANES

#define QS_LANES_FN __attribute__((target("avx2"), always_inline)) inline

QS_LANES_FN __m256d lt(__m256d a, __m256d b) { return _mm256_cmp_pd(a, b, _CMP_LT_OQ); }
QS_LANES_FN __m256d gt(__m256d a, __m256d b) { return _mm256_cmp_pd(a, b, _CMP_GT_OQ); }
// m ? a : b
QS_LANES_FN __m256d sel(__m256d m, __m256d a, __m256d b) { return _mm256_blendv_pd(b, a, m); }
QS_LANES_FN __m256d sign_bit() { return _mm256_set1_pd(-0.0); }
// std::abs: the sign bit cleared
QS_LANES_FN __m256d vabs(__m256d a) { return _mm256_andnot_pd(sign_bit(), a); }
// std::copysign(mag, sgn)
QS_LANES_FN __m256d vcopysign(__m256d mag, __m256d sgn) {
  return _mm256_or_pd(_mm256_andnot_pd(sign_bit(), mag), _mm256_and_pd(sign_bit(), sgn));
}
// std::min(a, b) = (b < a) ? b : a;  std::max(a, b) = (a < b) ? b : a
QS_LANES_FN __m256d vmin(__m256d a, __m256d b) { return sel(lt(b, a), b, a); }
QS_LANES_FN __m256d vmax(__m256d a, __m256d b) { return sel(lt(a, b), b, a); }

// rows r0..r3 -> columns c0..c3 (c_f = field f of the four records)
QS_LANES_FN void transpose(__m256d r0, __m256d r1, __m256d r2, __m256d r3, __m256d& c0, __m256d& c1, __m256d& c2,
                           __m256d& c3) {
  const __m256d t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);
  const __m256d t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
  c0 = _mm256_permute2f128_pd(t0, t2, 0x20);
  c1 = _mm256_permute2f128_pd(t1, t3, 0x20);
  c2 = _mm256_permute2f128_pd(t0, t2, 0x31);
  c3 = _mm256_permute2f128_pd(t1, t3, 0x31);
}

struct Lanes4 {
  __m256d x, y, vx, vy, w, r, im;
};

// The kernel records of four particles, field by field.
QS_LANES_FN Lanes4 load4(const KernelParticle<double>* H, std::uint32_t a, std::uint32_t b, std::uint32_t c,
                         std::uint32_t d) {
  static_assert(sizeof(KernelParticle<double>) == 64 && alignof(KernelParticle<double>) == 64);
  Lanes4 o;
  __m256d unused;
  transpose(_mm256_load_pd(&H[a].x), _mm256_load_pd(&H[b].x), _mm256_load_pd(&H[c].x), _mm256_load_pd(&H[d].x), o.x,
            o.y, o.vx, o.vy);
  transpose(_mm256_load_pd(&H[a].w), _mm256_load_pd(&H[b].w), _mm256_load_pd(&H[c].w), _mm256_load_pd(&H[d].w), o.w,
            o.r, o.im, unused);
  return o;
}

// tangential_force (contact_laws.h), per lane
QS_LANES_FN __m256d tangential4(__m256d& xi, __m256d vt, __m256d dt, __m256d kt, __m256d eta_t, __m256d mu,
                                __m256d fn) {
  const __m256d zero = _mm256_setzero_pd();
  xi = xi + vt * dt;
  __m256d ft = (-kt) * xi - eta_t * vt;
  const __m256d cap = mu * fn;
  const __m256d capped = gt(vabs(ft), cap);
  ft = sel(capped, vcopysign(cap, ft), ft);
  xi = sel(capped, sel(gt(kt, zero), (-ft) / kt, zero), xi);
  return ft;
}

struct Coeffs4 {
  __m256d E_eff, kn, kt_factor, alpha, tdr, mu, mu_roll;
};

QS_LANES_FN Coeffs4 coeffs4(const PairCoeffs<double>* c, const std::uint32_t idx[4]) {
  Coeffs4 o;
  if (idx[0] == idx[1] && idx[0] == idx[2] && idx[0] == idx[3]) {
    const PairCoeffs<double>& p = c[idx[0]];
    o.E_eff = _mm256_set1_pd(p.E_eff);
    o.kn = _mm256_set1_pd(p.kn);
    o.kt_factor = _mm256_set1_pd(p.kt_factor);
    o.alpha = _mm256_set1_pd(p.alpha);
    o.tdr = _mm256_set1_pd(p.tdr);
    o.mu = _mm256_set1_pd(p.mu);
    o.mu_roll = _mm256_set1_pd(p.mu_roll);
    return o;
  }
  const PairCoeffs<double>&p0 = c[idx[0]], &p1 = c[idx[1]], &p2 = c[idx[2]], &p3 = c[idx[3]];
  o.E_eff = _mm256_set_pd(p3.E_eff, p2.E_eff, p1.E_eff, p0.E_eff);
  o.kn = _mm256_set_pd(p3.kn, p2.kn, p1.kn, p0.kn);
  o.kt_factor = _mm256_set_pd(p3.kt_factor, p2.kt_factor, p1.kt_factor, p0.kt_factor);
  o.alpha = _mm256_set_pd(p3.alpha, p2.alpha, p1.alpha, p0.alpha);
  o.tdr = _mm256_set_pd(p3.tdr, p2.tdr, p1.tdr, p0.tdr);
  o.mu = _mm256_set_pd(p3.mu, p2.mu, p1.mu, p0.mu);
  o.mu_roll = _mm256_set_pd(p3.mu_roll, p2.mu_roll, p1.mu_roll, p0.mu_roll);
  return o;
}

/// Evaluates the entries q0 .. q0 + 3 of a chunk whose first entry is k0 (pair_entry per lane):
/// writes their forces into out and their history; returns the lanes whose overlap is beyond
/// ovl_frac (a bit mask).
template <class Normal, bool kRolling>
QS_LANES_FN int eval4(const KernelParticle<double>* __restrict H, const std::uint32_t* __restrict nbj,
                      const PairCoeffs<double>* coeffs, int nmat, double dt_hist, double ovl_frac,
                      double* __restrict hxi, double* __restrict hpsi, std::uint32_t k0, std::uint32_t q0,
                      ChunkForces& out) {
  const std::uint32_t k = k0 + q0;
  const std::uint32_t* i4 = out.row + q0;
  const std::uint32_t j0 = nbj[k], j1 = nbj[k + 1], j2 = nbj[k + 2], j3 = nbj[k + 3];
  const Lanes4 pi = load4(H, i4[0], i4[1], i4[2], i4[3]);
  const Lanes4 pj = load4(H, j0, j1, j2, j3);
  const std::uint32_t cidx[4] = {H[i4[0]].type * nmat + H[j0].type, H[i4[1]].type * nmat + H[j1].type,
                                 H[i4[2]].type * nmat + H[j2].type, H[i4[3]].type * nmat + H[j3].type};
  const Coeffs4 c = coeffs4(coeffs, cidx);
  const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0);
  const __m256d dt = _mm256_set1_pd(dt_hist);

  const __m256d dx = pi.x - pj.x, dy = pi.y - pj.y;
  const __m256d ri = pi.r, rj = pj.r, rs = ri + rj;
  const __m256d r2 = dx * dx + dy * dy;
  const __m256d touch = _mm256_cmp_pd(r2, rs * rs, _CMP_NGE_UQ);  // !(r2 >= rs^2)
  const __m256d r = _mm256_sqrt_pd(r2);
  const __m256d inv_r = one / r;
  const __m256d nx = dx * inv_r, ny = dy * inv_r;
  const __m256d delta = rs - r;
  const __m256d over = _mm256_and_pd(touch, gt(delta, _mm256_set1_pd(ovl_frac) * vmin(ri, rj)));
  const __m256d Reff = ri * rj / rs;
  const __m256d meff = one / (pi.im + pj.im);
  const __m256d dvx = pi.vx - pj.vx, dvy = pi.vy - pj.vy;
  const __m256d vn = dvx * nx + dvy * ny;

  // contact_force
  __m256d S, fe;
  if constexpr (Normal::kind == NormalLaw::hertz) {
    S = _mm256_set1_pd(2.0) * c.E_eff * _mm256_sqrt_pd(Reff * delta);
    fe = _mm256_set1_pd(2.0 / 3.0) * S * delta;
  } else {
    S = c.kn;
    fe = c.kn * delta;
  }
  const __m256d eta_n = c.alpha * _mm256_sqrt_pd(meff * S);
  const __m256d fn = vmax(fe - eta_n * vn, zero);
  __m256d ft = zero, ti, tj;
  if constexpr (!frictionless_v<Normal>) {
    const __m256d vt = (-dvx) * ny + dvy * nx - (pi.w * ri + pj.w * rj);
    const __m256d kt = c.kt_factor * S;
    const __m256d eta_t = c.tdr * eta_n;
    __m256d xi = _mm256_loadu_pd(hxi + k);
    ft = tangential4(xi, vt, dt, kt, eta_t, c.mu, fn);
    _mm256_storeu_pd(hxi + k, sel(touch, xi, zero));
    if constexpr (kRolling) {
      const __m256d vr = Reff * (pi.w - pj.w);
      __m256d psi = _mm256_loadu_pd(hpsi + k);
      const __m256d fr = tangential4(psi, vr, dt, kt, eta_t, c.mu_roll, fn);
      _mm256_storeu_pd(hpsi + k, sel(touch, psi, zero));
      ti = (-ri) * ft + Reff * fr;
      tj = (-rj) * ft - Reff * fr;
    } else {
      ti = (-ri) * ft + zero;
      tj = (-rj) * ft - zero;
    }
  } else {  // Frictionless<law>: no tangential piece, no torque, the history untouched
    (void)hxi, (void)hpsi, (void)dt;
    ti = (-ri) * ft + zero;
    tj = (-rj) * ft - zero;
  }
  const __m256d Fx = fn * nx - ft * ny, Fy = fn * ny + ft * nx;
  const __m256d mzero = sign_bit();
  _mm256_store_pd(out.fx_row + q0, sel(touch, Fx, mzero));
  _mm256_store_pd(out.fy_row + q0, sel(touch, Fy, mzero));
  _mm256_store_pd(out.ti_row + q0, sel(touch, ti, mzero));
  _mm256_store_pd(out.fx_par + q0, sel(touch, Fx, zero));
  _mm256_store_pd(out.fy_par + q0, sel(touch, Fy, zero));
  _mm256_store_pd(out.tj_par + q0, sel(touch, tj, mzero));
  _mm256_store_pd(out.fn + q0, fn);
  _mm256_store_pd(out.ft + q0, ft);
  const int t = _mm256_movemask_pd(touch);
  out.touch[q0] = t & 1;
  out.touch[q0 + 1] = (t >> 1) & 1;
  out.touch[q0 + 2] = (t >> 2) & 1;
  out.touch[q0 + 3] = (t >> 3) & 1;
  return _mm256_movemask_pd(over);
}

/// Evaluates the entries q_begin .. q_end (a multiple of four apart) of a chunk whose first
/// entry is k0; returns true when an overlap beyond ovl_frac was seen.
template <class Normal, bool kRolling>
__attribute__((target("avx2"))) bool eval_groups(const KernelParticle<double>* __restrict H,
                                                 const std::uint32_t* __restrict nbj, const PairCoeffs<double>* coeffs,
                                                 int nmat, double dt_hist, double ovl_frac, double* __restrict hxi,
                                                 double* __restrict hpsi, std::uint32_t k0, std::uint32_t q_begin,
                                                 std::uint32_t q_end, ChunkForces& out) {
  int over = 0;
  for (std::uint32_t q = q_begin; q < q_end; q += 4)
    over |= eval4<Normal, kRolling>(H, nbj, coeffs, nmat, dt_hist, ovl_frac, hxi, hpsi, k0, q, out);
  return over != 0;
}

#undef QS_LANES_FN

/// True when this CPU runs the lane kernel (checked once).
inline bool cpu_has_lanes() {
  static const bool ok = __builtin_cpu_supports("avx2");
  return ok;
}

#else

inline bool cpu_has_lanes() { return false; }

#endif

}  // namespace qs::lanes
