#include "sim/restitution.h"

#include <cmath>
#include <map>
#include <mutex>
#include <utility>

#include "sim/numerics/ode.h"
#include "sim/numerics/roots.h"

namespace qs {

namespace {

struct Result {
  double e;
  double duration;
};

// Integrates the scaled collision with RK4 (numerics::rk4_step) at a fixed step h until
// separation (x back to 0).
Result integrate(NormalLaw law, double alpha) {
  const double c = law == NormalLaw::hertz ? alpha * std::sqrt(1.5) : alpha;
  auto accel = [&](double x, double v) {
    if (x <= 0) return 0.0;
    double fe, fd;
    if (law == NormalLaw::hertz) {
      fe = x * std::sqrt(x);
      fd = c * std::sqrt(std::sqrt(x)) * v;
    } else {
      fe = x;
      fd = c * v;
    }
    const double f = fe + fd;
    return f > 0 ? -f : 0.0;  // clamp: no attractive force
  };
  const double h = 2e-5;
  numerics::State2 y{0, 1};
  double t = 0;
  for (long k = 0; k < 50000000; ++k) {
    const numerics::State2 yn = numerics::rk4_step(accel, y, h);
    if (yn.x <= 0 && t > 0) {
      // separation inside this step: interpolate the crossing linearly
      const double s = y.x / (y.x - yn.x);
      return {-(y.v + s * (yn.v - y.v)), t + s * h};
    }
    y = yn;
    t += h;
    if (y.v >= 0 && y.x <= 0) break;  // fully stopped (cannot happen for finite alpha)
  }
  return {0.0, t};
}

}  // namespace

double restitution_for_alpha(NormalLaw law, double alpha) { return integrate(law, alpha).e; }
double scaled_contact_duration(NormalLaw law, double alpha) { return integrate(law, alpha).duration; }

double alpha_for_restitution(NormalLaw law, double e) {
  if (e >= 1.0) return 0.0;
  static std::mutex mutex;
  static std::map<std::pair<int, double>, double> cache;
  const std::lock_guard<std::mutex> lock(mutex);
  const auto key = std::make_pair(static_cast<int>(law), e);
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  // e(alpha) falls monotonically from 1 at alpha = 0; bracket then bisect
  double hi = 1.0;
  while (restitution_for_alpha(law, hi) > e) hi *= 2;
  const double alpha = numerics::bisect([&](double a) { return restitution_for_alpha(law, a) > e; }, 0.0, hi,
                                        {.max_iterations = 60, .rel_tol = 1e-12});
  cache.emplace(key, alpha);
  return alpha;
}

}  // namespace qs
