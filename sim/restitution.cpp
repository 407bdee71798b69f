#include "sim/restitution.h"

#include <cmath>
#include <map>
#include <mutex>
#include <utility>

namespace qs {

namespace {

struct Result {
  double e;
  double duration;
};

// Integrates the scaled collision with classical RK4 at step h until separation (x back to 0).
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
  double x = 0, v = 1, t = 0;
  for (long k = 0; k < 50000000; ++k) {
    const double k1x = v, k1v = accel(x, v);
    const double k2x = v + 0.5 * h * k1v, k2v = accel(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
    const double k3x = v + 0.5 * h * k2v, k3v = accel(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
    const double k4x = v + h * k3v, k4v = accel(x + h * k3x, v + h * k3v);
    const double xn = x + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
    const double vn = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (xn <= 0 && t > 0) {
      // separation inside this step: interpolate the crossing linearly
      const double s = x / (x - xn);
      return {-(v + s * (vn - v)), t + s * h};
    }
    x = xn;
    v = vn;
    t += h;
    if (v >= 0 && x <= 0) break;  // fully stopped (cannot happen for finite alpha)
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
  double lo = 0.0, hi = 1.0;
  while (restitution_for_alpha(law, hi) > e) hi *= 2;
  for (int it = 0; it < 60 && hi - lo > 1e-12 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (restitution_for_alpha(law, mid) > e ? lo : hi) = mid;
  }
  const double alpha = 0.5 * (lo + hi);
  cache.emplace(key, alpha);
  return alpha;
}

}  // namespace qs
