// The analytic penetration model; see penetration.h for the equations and the numerics.
#include "sim/model/penetration.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "sim/core.h"
#include "sim/numerics/ode.h"
#include "sim/numerics/roots.h"

namespace qs::model {
namespace {

void positive(const char* key, double v) {
  if (!std::isfinite(v) || !(v > 0)) refuse_range(key, v, "finite and > 0");
}

/// E(y) = expm1(y) / y, E(0) = 1.
double E(double y) { return y == 0 ? 1.0 : std::expm1(y) / y; }

/// phi(x) = (x + expm1(-x)) / x, rising from 0 to 1.
double phi(double x) { return x_plus_expm1(x) / x; }
/// 1 - phi(x) = -expm1(-x) / x, falling from 1 to 0.
double one_minus_phi(double x) { return -std::expm1(-x) / x; }

/// The root of a monotone f on [lo, hi] (f(lo) and f(hi) of opposite signs, or zero) to the last
/// representable bit, by sim's one root finder (numerics::bisect); geometric midpoints while the
/// bracket spans more than a factor 4 (Eq. 8's bracket can span 300 decades).
template <class F>
double bisect(F&& f, double lo, double hi) {
  const bool lo_negative = f(lo) < 0;
  return numerics::bisect([&](double x) { return (f(x) < 0) == lo_negative; }, lo, hi, {.geometric = true});
}

struct State {
  double z, v;
};

class Rhs {
 public:
  explicit Rhs(const Params& p) : p_(p), gr_(groups(p)) {}
  double accel(double z, double v) const {
    // Eq. 2 from the groups held here (resistance() would validate and recompute them per call)
    return p_.g - gr_.F_sat * -std::expm1(-std::max(z, 0.0) / gr_.L) / gr_.mass - p_.k / gr_.mass * v * std::abs(v);
  }
  /// One step of length h from y: two RK4 steps of h / 2 (numerics::rk4_step, sim's one ODE
  /// integrator) and one of h; RK4's local error is O(h^5), so the halves' is 1/16 of the whole
  /// step's and d = (halves - whole) / 15 estimates it (Richardson). The step returns halves + d
  /// (fifth order, local extrapolation, as Dormand-Prince pairs propagate their higher order) and,
  /// with err, d.
  State step(State y, double h, State* err) const {
    const auto a = [this](double z, double v) { return accel(z, v); };
    const numerics::State2 y0{y.z, y.v};
    const numerics::State2 two = numerics::rk4_step(a, numerics::rk4_step(a, y0, 0.5 * h), 0.5 * h);
    const numerics::State2 one = numerics::rk4_step(a, y0, h);
    const State d{(two.x - one.x) / 15, (two.v - one.v) / 15};
    if (err) *err = d;
    return {two.x + d.z, two.v + d.v};
  }
  const Groups& gr() const { return gr_; }

 private:
  Params p_;
  Groups gr_;
};

/// The tau in (0, h] where g(step(y, tau)) crosses 0 (g > 0 at tau = 0, <= 0 at h), on the
/// stage solution, by the one root finder (bisect).
template <class G>
double locate(const Rhs& rhs, State y, double h, G&& g) {
  return bisect([&](double tau) { return -g(rhs.step(y, tau, nullptr)); }, 0.0, h);
}

}  // namespace

void validate(const Params& p) {
  positive("d_i", p.d_i);
  positive("rho_i", p.rho_i);
  positive("rho_p", p.rho_p);
  if (!std::isfinite(p.eps) || !(p.eps > 0 && p.eps < 1)) refuse_range("eps", p.eps, "porosity in (0, 1)");
  positive("D", p.D);
  positive("mu_w", p.mu_w);
  positive("K", p.K);
  positive("C_D", p.C_D);
  if (!std::isfinite(p.k) || p.k < 0) refuse_range("k", p.k, "finite and >= 0 (kg/m)");
  if (!std::isfinite(p.slab) || p.slab < 0)
    refuse_range("slab", p.slab, "0 (the paper's area pi d_i^2) or a layer thickness > 0 (m)");
  positive("g", p.g);
}

Groups groups(const Params& p) {
  validate(p);
  Groups gr{};
  gr.psi = p.rho_i / p.rho_p;
  gr.eta = p.D / p.d_i;
  gr.delta_b = 6 * (1 - p.eps);
  gr.xi_b = 4 * p.mu_w * p.K;
  gr.rho_b = (1 - p.eps) * p.rho_p;
  gr.mass = p.rho_i * std::numbers::pi * p.d_i * p.d_i * p.d_i / 6;
  gr.area = p.slab > 0 ? p.d_i * p.slab : std::numbers::pi * p.d_i * p.d_i;
  gr.a = p.slab > 0 ? p.slab / (std::numbers::pi * p.d_i) : 1.0;
  gr.L = p.D / gr.xi_b;
  gr.F_sat = p.C_D * gr.area * gr.rho_b * p.g * gr.L;
  return gr;
}

double janssen_stress(const Params& p, double z) {
  const Groups gr = groups(p);
  if (!std::isfinite(z) || z < 0) refuse_range("z", z, "depth >= 0 (m)");
  return gr.rho_b * p.g * gr.L * -std::expm1(-z / gr.L);
}

double resistance(const Params& p, double z) { return p.C_D * groups(p).area * janssen_stress(p, z); }

double psi_c(const Params& p) {
  const Groups gr = groups(p);
  return p.C_D * gr.a * gr.delta_b * gr.eta / gr.xi_b;
}

double x_plus_expm1(double x) {
  if (x < 0.2) {
    // x^2 (1/2! - x/3! + x^2/4! - ...), 15 terms: truncation below 1e-20 relative at x = 0.2
    double s = 0;
    double fact = 1;
    for (int n = 2; n <= 16; ++n) fact *= n;  // 16!
    for (int n = 16; n >= 2; --n) {
      s = 1.0 / fact - x * s;
      fact /= n;
    }
    return x * x * s;
  }
  return x + std::expm1(-x);
}

Arrest z_max_eq8(const Params& p) {
  const Groups gr = groups(p);
  const double pc = p.C_D * gr.a * gr.delta_b * gr.eta / gr.xi_b;
  const double s = gr.psi / pc;
  Arrest a;
  if (!(s < 1)) return a;
  const double t = (pc - gr.psi) / pc;  // 1 - s without cancellation
  const double lo = 2 * s, hi = 1 / t;
  double x;
  if (s <= 0.5)
    x = bisect([&](double xx) { return phi(xx) - s; }, lo, hi);
  else
    x = bisect([&](double xx) { return t - one_minus_phi(xx); }, lo, hi);
  a.arrests = true;
  a.x = x;
  a.gamma = x / gr.xi_b;
  a.z_max = a.gamma * p.D;
  return a;
}

double z_max_eq10(const Params& p) {
  const Groups gr = groups(p);
  return 2 * p.d_i * p.rho_i / (p.C_D * gr.a * gr.delta_b * p.rho_p);
}

double speed_squared(const Params& p, double z) {
  const Groups gr = groups(p);
  if (!std::isfinite(z) || z < 0) refuse_range("z", z, "depth >= 0 (m)");
  const double f = gr.F_sat / gr.mass, beta = 2 * p.k / gr.mass, c = beta - 1 / gr.L;
  // exp(-beta z) E(c z), written so that neither factor overflows
  const double T = c >= 0 ? std::exp(-z / gr.L) * E(-c * z) : std::exp(-beta * z) * E(c * z);
  return 2 * (p.g - f) * z * E(-beta * z) + 2 * f * z * T;
}

std::optional<double> z_max_drag(const Params& p) {
  const Arrest a = z_max_eq8(p);
  if (!a.arrests) return std::nullopt;
  if (p.k == 0) return a.z_max;
  // speed_squared / z is 2 g > 0 at 0 and < 0 at Eq. 8's root (drag only slows): the first sign
  // change on a 64-point grid, then bisection
  auto u = [&](double z) { return speed_squared(p, z) / z; };
  double lo = 0, hi = a.z_max;
  for (int j = 1; j <= 64; ++j) {
    const double z = a.z_max * j / 64;
    if (u(z) <= 0) {
      hi = z;
      break;
    }
    lo = z;
  }
  if (lo == 0) lo = hi * 1e-300;
  return bisect([&](double z) { return -u(z); }, lo, hi);
}

std::optional<double> terminal_velocity(const Params& p) {
  const Groups gr = groups(p);
  const double excess = gr.mass * p.g - gr.F_sat;
  if (!(p.k > 0) || !(excess > 0)) return std::nullopt;
  return std::sqrt(excess / p.k);
}

const char* stop_name(Stop s) {
  switch (s) {
    case Stop::arrested:
      return "arrested";
    case Stop::bottom:
      return "bottom";
    case Stop::time_limit:
      return "time-limit";
  }
  return "?";
}

Trajectory integrate(const Params& p, const TrajectoryOptions& o) {
  validate(p);
  if (!std::isfinite(o.depth_limit) || o.depth_limit < 0)
    refuse_range("depth_limit", o.depth_limit, ">= 0 (m; 0 = no limit)");
  if (!std::isfinite(o.t_max) || !(o.t_max > 0)) refuse_range("t_max", o.t_max, "finite and > 0 (s)");
  if (!std::isfinite(o.rtol) || !(o.rtol >= 1e-14 && o.rtol <= 1e-2)) refuse_range("rtol", o.rtol, "1e-14 .. 1e-2");
  for (std::size_t i = 0; i < o.times.size(); ++i)
    if (!std::isfinite(o.times[i]) || o.times[i] < 0 || (i > 0 && o.times[i] < o.times[i - 1]))
      refuse_range("times[" + std::to_string(i) + "]", o.times[i], "finite, >= 0 and not decreasing");

  const Rhs rhs(p);
  const double zs = p.d_i, vs = std::sqrt(p.g * p.d_i);  // error scales
  const bool sampled = !o.times.empty();
  Trajectory tr;
  State y{0, 0};
  double t = 0;
  std::size_t next = 0;  // next requested time
  auto record = [&](double tt, State s, double a) { tr.points.push_back({tt, s.z, s.v, a}); };
  auto emit_until = [&](double tt, State s, double a) {  // requested times <= tt, at state s
    while (next < o.times.size() && o.times[next] <= tt) record(o.times[next++], s, a);
  };
  if (sampled)
    emit_until(0, y, rhs.accel(0, 0));
  else
    record(0, y, rhs.accel(0, 0));

  double h = 1e-3 * std::sqrt(p.d_i / p.g);
  const double safety = 0.9, min_fac = 0.2, max_fac = 5;
  double err_prev = 1e-4;
  bool stopped = false;
  while (!stopped) {
    if (tr.steps + tr.rejected > 50'000'000)
      throw NumericalFailure("model trajectory: no end after 5e7 steps (is a parameter extreme?)", tr.steps, -1,
                             "no-end");
    double target = o.t_max;
    if (sampled && next < o.times.size()) target = std::min(target, o.times[next]);
    bool hits_target = false;
    const double h_free = h;  // the controller's proposal before clipping to a target time
    double hh = h;
    if (t + hh >= target) {
      hh = target - t;
      hits_target = true;
    }
    State err{};
    State y1 = rhs.step(y, hh, &err);
    const double en = std::max(std::abs(err.z) / (o.rtol * (zs + std::max(std::abs(y.z), std::abs(y1.z)))),
                               std::abs(err.v) / (o.rtol * (vs + std::max(std::abs(y.v), std::abs(y1.v)))));
    if (!(en <= 1)) {
      ++tr.rejected;
      h = hh * std::max(min_fac, safety * std::pow(std::isfinite(en) ? en : 1e10, -0.2));
      continue;
    }
    ++tr.steps;
    // events within the step: v returns to 0 (after the start), z reaches the floor
    double tau = hh;
    Stop ev = Stop::time_limit;
    bool event = false;
    if (y.v > 0 && y1.v <= 0) {
      tau = locate(rhs, y, hh, [](State s) { return s.v; });
      ev = Stop::arrested;
      event = true;
    }
    if (o.depth_limit > 0 && y1.z >= o.depth_limit && y.z < o.depth_limit) {
      const double tz = locate(rhs, y, hh, [&](State s) { return o.depth_limit - s.z; });
      if (!event || tz < tau) tau = tz, ev = Stop::bottom;
      event = true;
    }
    if (event) {
      State ys = rhs.step(y, tau, nullptr);
      const double ts = t + tau;
      if (ev == Stop::arrested) ys.v = 0;
      if (ev == Stop::bottom) ys.z = o.depth_limit;
      tr.v_peak = std::max(tr.v_peak, ys.v);
      tr.stop = ev;
      tr.t_stop = ts, tr.z_stop = ys.z, tr.v_stop = ys.v;
      if (sampled) {
        // requested times inside the step: the stage solution from its start (before the event)
        while (next < o.times.size() && o.times[next] <= ts) {
          const State yi = rhs.step(y, o.times[next] - t, nullptr);
          record(o.times[next++], yi, rhs.accel(yi.z, yi.v));
        }
        const State rest{ys.z, 0};
        while (next < o.times.size()) record(o.times[next++], rest, 0);
      } else {
        record(ts, ys, rhs.accel(ys.z, ys.v));
      }
      stopped = true;
      break;
    }
    t = hits_target ? target : t + hh;
    y = y1;
    tr.v_peak = std::max(tr.v_peak, y.v);
    if (sampled)
      emit_until(t, y, rhs.accel(y.z, y.v));
    else
      record(t, y, rhs.accel(y.z, y.v));
    if (t >= o.t_max) {
      tr.stop = Stop::time_limit;
      tr.t_stop = t, tr.z_stop = y.z, tr.v_stop = y.v;
      if (sampled)
        while (next < o.times.size()) record(o.times[next++], y, rhs.accel(y.z, y.v));
      stopped = true;
      break;
    }
    // PI step-size control (Gustafsson): exponents 0.7/5 and 0.4/5
    const double fac = safety * std::pow(std::max(en, 1e-10), -0.14) * std::pow(err_prev, 0.08);
    err_prev = std::max(en, 1e-4);
    h = hh * std::clamp(fac, min_fac, max_fac);
    if (hits_target) h = std::max(h, h_free);  // a clipped step says nothing about the step size
  }
  return tr;
}

}  // namespace qs::model
