// Regime classifier (sim/regime.h) on synthetic kinematics curves with closed forms:
//  1. arrested: z = Z (1 - exp(-t/tau));
//  2. terminal: v = v_t tanh(t/tau), z = v_t tau ln cosh(t/tau), to the bottom;
//  3. accelerating: constant acceleration from rest to the bottom; 3b. decelerating: constant
//     acceleration to a peak, then constant deceleration to the bottom;
//  4. borderline: plateau just over / under plateau_fraction (tanh, boundary solved from the closed
//     form), a slowly accelerating v = v0 (1 + s t) just inside / outside the band, the floor
//     exclusion;
//  5. undetermined; 6. refused input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "sim/core.h"
#include "sim/regime.h"

namespace qs {
namespace {

constexpr double kH = 0.5;  // m, bed depth of the bottom-reaching curves

// n + 1 samples at t_k = t_end k / n (evenly spaced, the last one exactly at t_end).
std::vector<KinematicsSample> sample_curve(double t_end, int n, const std::function<double(double)>& z,
                                           const std::function<double(double)>& v) {
  std::vector<KinematicsSample> out(static_cast<std::size_t>(n) + 1);
  for (int k = 0; k <= n; ++k) {
    KinematicsSample& s = out[static_cast<std::size_t>(k)];
    s.step = k;
    s.time = k == n ? t_end : t_end * k / n;
    s.depth = z(s.time);
    s.velocity = v(s.time);
  }
  return out;
}

double max_depth(const std::vector<KinematicsSample>& s) {
  double m = -std::numeric_limits<double>::infinity();
  for (const auto& x : s) m = std::max(m, x.depth);
  return m;
}

// Finds x in [lo, hi] with f(x) = 0 by bisection; f(lo) and f(hi) must have opposite signs.
double bisect(const std::function<double(double)>& f, double lo, double hi) {
  const bool lo_pos = f(lo) > 0;
  EXPECT_NE(lo_pos, f(hi) > 0) << "root not bracketed";
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    ((f(mid) > 0) == lo_pos ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// v = v_t tanh(t/tau), z = v_t tau ln cosh(t/tau) (exact integral), written to stay finite for
// large t/tau.
struct TanhCurve {
  double vt, tau;
  double v(double t) const { return vt * std::tanh(t / tau); }
  double z(double t) const {
    const double x = t / tau;
    return vt * tau * (x + std::log1p(std::exp(-2 * x)) - std::log(2.0));
  }
  // the time at which z = depth: tau acosh(exp(y)) = tau (y + ln(1 + sqrt(1 - exp(-2y)))), y = depth/(v_t tau)
  double t_at(double depth) const {
    const double y = depth / (vt * tau);
    return tau * (y + std::log1p(std::sqrt(-std::expm1(-2 * y))));
  }
  std::vector<KinematicsSample> to_depth(double depth, int n) const {
    return sample_curve(
        t_at(depth), n, [this](double t) { return z(t); }, [this](double t) { return v(t); });
  }
  // The continuous in-tolerance boundary for a curve that ends at depth H: the start time t_s of the
  // longest final interval [t_s, T] with v(T) - v(t_s) <= 2 tol mean(v), mean(v) = (z(T) - z(t_s)) / (T - t_s)
  // (v increases, so max - min = v(T) - v(t_s)). Returns the plateau's start depth z(t_s).
  double plateau_start_depth(double tol) const {
    const double T = t_at(kH);
    auto g = [&](double ts) { return v(T) - v(ts) - 2 * tol * (z(T) - z(ts)) / (T - ts); };
    return z(bisect(g, 0.0, T * (1 - 1e-12)));
  }
};

RegimeCriteria criteria(double bottom_exclusion = 0.0) {
  RegimeCriteria c;
  c.bottom_exclusion = bottom_exclusion;
  return c;
}

// 1. Arrested: z = Z (1 - exp(-t/tau)), v = dz/dt = Z/tau exp(-t/tau).
TEST(RegimeArrested, ExponentialApproachIsArrested) {
  const double Z = 0.03, tau = 0.01;
  const auto s = sample_curve(
      10 * tau, 1000, [&](double t) { return Z * (1 - std::exp(-t / tau)); },
      [&](double t) { return Z / tau * std::exp(-t / tau); });
  const RegimeResult r = classify(s, kH, true, false, criteria());
  EXPECT_EQ(r.regime, Regime::arrested);
  EXPECT_STREQ(regime_name(r.regime), "arrested");
  EXPECT_NEAR(r.z_max, max_depth(s), 1e-12);
  EXPECT_NEAR(r.z_max, Z * (1 - std::exp(-10.0)), 1e-12);
  EXPECT_NEAR(r.v_peak, Z / tau, 1e-12);  // at t = 0
  EXPECT_EQ(r.v_terminal, 0.0);
  EXPECT_FALSE(r.reason.empty());
  // arrested wins over reached_bottom (the rules are applied in order)
  EXPECT_EQ(classify(s, kH, true, true, criteria()).regime, Regime::arrested);
}

// 2. Terminal velocity: v = v_t tanh(t/tau), to depth H; 1e5 samples (the size of a real run).
TEST(RegimeTerminal, TanhReachesTerminalVelocity) {
  const TanhCurve curve{0.3, 0.02};
  const auto s = curve.to_depth(kH, 100000);
  const RegimeResult r = classify(s, kH, false, true, criteria());
  ASSERT_EQ(r.regime, Regime::terminal_velocity) << r.reason;
  EXPECT_STREQ(regime_name(r.regime), "terminal-velocity");
  EXPECT_NEAR(r.v_terminal, 0.3, 0.01 * 0.3);
  EXPECT_GE(r.plateau_end - r.plateau_start, 0.3 * kH);
  EXPECT_NEAR(r.plateau_end, kH, 1e-9);
  // the band is reached where v(T) - v(t_s) <= 0.1 mean, i.e. tanh(t_s/tau) >= ~0.9: the closed form
  EXPECT_NEAR(r.plateau_start, curve.plateau_start_depth(0.05), 1e-4);
  EXPECT_NEAR(r.z_max, kH, 1e-9);
  EXPECT_NEAR(r.v_peak, curve.v(curve.t_at(kH)), 1e-12);
}

// 3. Accelerating: constant acceleration a from rest to H.
TEST(RegimeAccelerating, ConstantAccelerationIsAccelerating) {
  const double a = 5.0, T = std::sqrt(2 * kH / a);
  const auto s = sample_curve(
      T, 10000, [&](double t) { return 0.5 * a * t * t; }, [&](double t) { return a * t; });
  const RegimeResult r = classify(s, kH, false, true, criteria());
  EXPECT_EQ(r.regime, Regime::accelerating) << r.reason;
  EXPECT_STREQ(regime_name(r.regime), "accelerating");
  EXPECT_EQ(r.v_terminal, 0.0);
  EXPECT_EQ(r.plateau_start, 0.0);
  EXPECT_EQ(r.plateau_end, 0.0);
  EXPECT_NEAR(r.z_max, kH, 1e-12);
  EXPECT_NEAR(r.v_peak, std::sqrt(2 * a * kH), 1e-12);
}

// 3b. Piecewise constant acceleration: from rest at a = 5 m/s^2 to the peak v1 at depth f H, then a
// constant deceleration to v_end = r v1 at H (its distance (1 - f) H = v1 tau (1 + r) / 2).
struct PeakThenSlow {
  double f, r, a = 5.0;
  double t1() const { return std::sqrt(2 * f * kH / a); }
  double v1() const { return a * t1(); }
  double tau() const { return 2 * (1 - f) * kH / (v1() * (1 + r)); }
  double b() const { return (1 - r) * v1() / tau(); }
  double T() const { return t1() + tau(); }
  double z(double t) const {
    if (t <= t1()) return 0.5 * a * t * t;
    const double u = std::min(t, T()) - t1();
    return f * kH + v1() * u - 0.5 * b() * u * u;
  }
  double v(double t) const { return t <= t1() ? a * t : v1() - b() * (std::min(t, T()) - t1()); }
};

TEST(RegimeDecelerating, SlowingFromAnEarlierPeakToTheFloorIsDeceleratingAndASmallSlowdownIsNot) {
  // peak at 0.5 H, then down to 0.6 of it at the floor: the final in-band stretch (speeds within
  // +-5 % of their mean) has a mean about 0.63 of the peak, far below 0.9 of it
  const PeakThenSlow slow{0.5, 0.6};
  const auto s = sample_curve(
      slow.T(), 20000, [&](double t) { return slow.z(t); }, [&](double t) { return slow.v(t); });
  const RegimeResult r = classify(s, kH, false, true, criteria());
  EXPECT_EQ(r.regime, Regime::decelerating) << r.reason;
  EXPECT_STREQ(regime_name(r.regime), "decelerating");
  EXPECT_EQ(parse_regime("decelerating"), Regime::decelerating);
  EXPECT_EQ(r.v_terminal, 0.0);
  EXPECT_NEAR(r.v_peak, slow.v1(), 1e-3 * slow.v1());
  EXPECT_NEAR(r.z_max, kH, 1e-9);
  EXPECT_NE(r.reason.find("slowing down"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("at depth 0.25"), std::string::npos) << r.reason;  // the peak, at f H

  // peak at 0.9 H, then down to 0.96 of it: the in-band stretch reaches back into the rise (to about
  // 0.9 of the peak speed, 0.73 H), spans about 0.27 H < 0.3 H, and its mean is about 0.96 of the
  // peak: still accelerating by the rule, not decelerating and not a terminal velocity
  const PeakThenSlow small{0.9, 0.96};
  const auto s2 = sample_curve(
      small.T(), 20000, [&](double t) { return small.z(t); }, [&](double t) { return small.v(t); });
  const RegimeResult r2 = classify(s2, kH, false, true, criteria());
  EXPECT_EQ(r2.regime, Regime::accelerating) << r2.reason;
}

// The arrest rule (at_rest): the mean speed over the trailing window, not the instantaneous one.
// A rattle at a fixed depth, v = 5 mm/s sin(2 pi 1.13 kHz t) (displacement amplitude 0.7 um), has
// |v| >= 1 mm/s about 87 % of the time (the old per-sample rule never fired on such a run: the paper bed
// at psi = 10, zeta = 3.5, balanced, rattled at 111.45 mm for 0.9 s), yet is at rest; a creep at
// 1.5 mm/s is not, one at 0.5 mm/s is; fewer than `time` of samples is not.
TEST(RegimeArrestRule, TheMeanSpeedOverTheWindowDecidesSoARattleIsAtRestAndACreepIsNot) {
  const double speed = 1e-3, window = 0.02, w = 2 * 3.141592653589793 * 1130, amp = 5e-3;
  const auto rattle = sample_curve(
      0.05, 500, [&](double t) { return 0.1 - amp / w * std::cos(w * t); },
      [&](double t) { return amp * std::sin(w * t); });
  int fast = 0;
  for (const auto& s : rattle) fast += std::abs(s.velocity) >= speed;
  EXPECT_GT(fast, 350) << "the rattle's instantaneous speed is mostly above the arrest speed";
  EXPECT_TRUE(at_rest(rattle, speed, window));

  auto creep = [&](double v) {
    return sample_curve(
        0.05, 500, [&](double t) { return 0.1 + v * t; }, [&](double) { return v; });
  };
  EXPECT_FALSE(at_rest(creep(1.5e-3), speed, window));
  EXPECT_TRUE(at_rest(creep(0.5e-3), speed, window));
  // a window not yet covered: 15 ms of samples at rest
  const auto young = sample_curve(
      0.015, 150, [&](double) { return 0.1; }, [&](double) { return 0.0; });
  EXPECT_FALSE(at_rest(young, speed, window));
  EXPECT_FALSE(at_rest({}, speed, window));
  // a fall through the window's start: the range over the window is what counts
  const auto fall = sample_curve(
      0.05, 500, [&](double t) { return t < 0.035 ? 0.1 + 0.5 * t : 0.1175; },
      [&](double t) { return t < 0.035 ? 0.5 : 0.0; });
  EXPECT_FALSE(at_rest(fall, speed, window)) << "the last 20 ms include 5 ms of the fall";
}

// 4a. tanh curves whose in-tolerance final stretch spans 0.32 H and 0.28 H (plateau_fraction 0.3):
// tau is solved from the closed-form boundary (the span shrinks monotonically as tau grows).
TEST(RegimeBorderline, TanhPlateauJustOverAndJustUnderTheFraction) {
  const double vt = 0.3, tol = 0.05;
  auto span_fraction = [&](double tau) { return (kH - TanhCurve{vt, tau}.plateau_start_depth(tol)) / kH; };
  for (const double target : {0.32, 0.28}) {
    const double log_tau =
        bisect([&](double lt) { return span_fraction(std::exp(lt)) - target; }, std::log(1e-3), std::log(1e3));
    const TanhCurve curve{vt, std::exp(log_tau)};
    ASSERT_NEAR(span_fraction(curve.tau), target, 1e-9);
    const auto s = curve.to_depth(kH, 20000);
    const RegimeResult r = classify(s, kH, false, true, criteria());
    if (target > 0.3) {
      ASSERT_EQ(r.regime, Regime::terminal_velocity) << "tau = " << curve.tau << ": " << r.reason;
      // the classifier finds the analytical boundary to within 1 mm (0.2 % of H)
      EXPECT_NEAR(r.plateau_start, curve.plateau_start_depth(tol), 1e-3);
      EXPECT_NEAR((r.plateau_end - r.plateau_start) / kH, target, 2e-3);
    } else {
      EXPECT_EQ(r.regime, Regime::accelerating) << "tau = " << curve.tau << ": " << r.reason;
    }
  }
}

// 4b. v = v0 (1 + s t), z = v0 (t + s t^2 / 2), so v^2 = v0^2 + 2 v0 s z. Over the last 0.3 H the
// relative change rho = (v_H - v_a) / mean, mean = (v_H + v_a) / 2 (v linear in t, samples evenly
// spaced), with q = v_H / v_a = sqrt((1 + 2u) / (1 + 1.4u)), u = s H / v0: rho = 2 (q - 1) / (q + 1).
// Inverted: q = (2 + rho) / (2 - rho), u = (q^2 - 1) / (2 - 1.4 q^2). rho = 0.95 and 1.05 times 2 tol.
TEST(RegimeBorderline, SlowAccelerationJustInsideAndJustOutsideTheBand) {
  const double v0 = 0.2, tol = 0.05;
  for (const double factor : {0.95, 1.05}) {
    const double rho = factor * 2 * tol;
    const double q = (2 + rho) / (2 - rho);
    const double u = (q * q - 1) / (2 - 1.4 * q * q);
    const double slope = u * v0 / kH;  // s, 1/s
    const double T = (std::sqrt(1 + 2 * slope * kH / v0) - 1) / slope;
    const auto smp = sample_curve(
        T, 20000, [&](double t) { return v0 * (t + 0.5 * slope * t * t); },
        [&](double t) { return v0 * (1 + slope * t); });
    ASSERT_NEAR(smp.back().depth, kH, 1e-12);
    const double v_a = v0 * std::sqrt(1 + 2 * slope * 0.7 * kH / v0), v_h = smp.back().velocity;
    ASSERT_NEAR((v_h - v_a) / (0.5 * (v_h + v_a)), rho, 1e-12);
    const RegimeResult r = classify(smp, kH, false, true, criteria());
    if (factor < 1) {
      ASSERT_EQ(r.regime, Regime::terminal_velocity) << r.reason;
      // the plateau starts where rho reaches 2 tol exactly: v_s = v_H (2 - 2 tol) / (2 + 2 tol)
      const double v_s = v_h * (2 - 2 * tol) / (2 + 2 * tol);
      const double z_s = ((v_s / v0) * (v_s / v0) - 1) * v0 / (2 * slope);
      EXPECT_NEAR(r.plateau_start, z_s, 1e-4);
      EXPECT_NEAR(r.v_terminal, 0.5 * (v_s + v_h), 1e-4 * v_h);
    } else {
      EXPECT_EQ(r.regime, Regime::accelerating) << r.reason;
    }
  }
}

// 4c. A terminal curve (tanh, tau = 0.02 s) that decelerates at a constant rate in the last 5 mm
// (the floor is felt), from v_d to 0.2 v_t at H: terminal with bottom_exclusion = 5 mm, not with 0.
TEST(RegimeBorderline, BottomExclusionIgnoresTheFloor) {
  const TanhCurve curve{0.3, 0.02};
  const double zone = 0.005, z_d = kH - zone;
  const double t_d = curve.t_at(z_d), v_d = curve.v(t_d), v_end = 0.2 * curve.vt;
  const double decel = (v_d * v_d - v_end * v_end) / (2 * zone);
  const double T = t_d + (v_d - v_end) / decel;
  auto z = [&](double t) {
    return t <= t_d ? curve.z(t) : z_d + v_d * (t - t_d) - 0.5 * decel * (t - t_d) * (t - t_d);
  };
  auto v = [&](double t) { return t <= t_d ? curve.v(t) : v_d - decel * (t - t_d); };
  const auto s = sample_curve(T, 100000, z, v);
  ASSERT_NEAR(s.back().depth, kH, 1e-12);
  ASSERT_NEAR(s.back().velocity, v_end, 1e-12);

  const RegimeResult with = classify(s, kH, false, true, criteria(zone));
  ASSERT_EQ(with.regime, Regime::terminal_velocity) << with.reason;
  EXPECT_NEAR(with.v_terminal, 0.3, 0.01 * 0.3);
  EXPECT_LE(with.plateau_end, z_d);
  EXPECT_NEAR(with.plateau_end, z_d, 1e-4);  // the last sample above the zone
  EXPECT_GE(with.plateau_end - with.plateau_start, 0.3 * kH);
  EXPECT_NEAR(with.z_max, kH, 1e-12);

  // without the zone the floor's braking (to 0.2 v_t) ends the descent: no final plateau, and the
  // final speed far below the peak, so decelerating
  const RegimeResult without = classify(s, kH, false, true, criteria(0.0));
  EXPECT_EQ(without.regime, Regime::decelerating) << without.reason;
  EXPECT_NEAR(without.z_max, kH, 1e-12);
}

// A constant speed below min_speed all the way to the bottom is a plateau but not a terminal velocity.
TEST(RegimeBorderline, PlateauSlowerThanMinSpeedIsNotTerminal) {
  const double v = 5e-4, T = kH / v;
  const auto s = sample_curve(
      T, 1000, [&](double t) { return v * t; }, [&](double) { return v; });
  const RegimeResult r = classify(s, kH, false, true, criteria());
  EXPECT_EQ(r.regime, Regime::accelerating) << r.reason;
  EXPECT_NE(r.reason.find("min_speed"), std::string::npos) << r.reason;
  RegimeCriteria slow = criteria();
  slow.min_speed = 1e-4;
  const RegimeResult r2 = classify(s, kH, false, true, slow);
  EXPECT_EQ(r2.regime, Regime::terminal_velocity) << r2.reason;
  EXPECT_NEAR(r2.v_terminal, v, 1e-15);
  EXPECT_NEAR(r2.plateau_start, 0.0, 1e-15);
  EXPECT_NEAR(r2.plateau_end, kH, 1e-12);
}

// 5. Undetermined: neither flag. v = V (t/tau) exp(1 - t/tau) peaks at V at t = tau (a sample
// time) and z = V e tau (1 - (1 + t/tau) exp(-t/tau)) keeps growing, so z_max is the last depth.
TEST(RegimeUndetermined, NeitherFlagIsUndetermined) {
  const double V = 0.4, tau = 0.05, T = 3 * tau;
  auto z = [&](double t) { return V * std::exp(1.0) * tau * (1 - (1 + t / tau) * std::exp(-t / tau)); };
  auto v = [&](double t) { return V * (t / tau) * std::exp(1 - t / tau); };
  const auto s = sample_curve(T, 300, z, v);  // t = tau is sample 100
  const RegimeResult r = classify(s, kH, false, false, criteria());
  EXPECT_EQ(r.regime, Regime::undetermined);
  EXPECT_STREQ(regime_name(r.regime), "undetermined");
  EXPECT_NEAR(r.z_max, z(T), 1e-12);
  EXPECT_NEAR(r.v_peak, V, 1e-12);
  EXPECT_EQ(r.v_terminal, 0.0);
  EXPECT_FALSE(r.reason.empty());
}

// 6. Refused input: each bad criterion with its name, and bad samples / H.
TEST(RegimeValidation, RefusesEachBadCriterionByName) {
  EXPECT_NO_THROW(validate(RegimeCriteria{}));
  RegimeCriteria edge;
  edge.plateau_fraction = 1.0;  // inclusive
  EXPECT_NO_THROW(validate(edge));

  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  struct Bad {
    const char* field;
    double RegimeCriteria::*member;
    std::vector<double> values;
  };
  const std::vector<Bad> bad = {
      {"plateau_tolerance", &RegimeCriteria::plateau_tolerance, {0.0, 1.0, -0.1, 2.0, nan}},
      {"plateau_fraction", &RegimeCriteria::plateau_fraction, {0.0, -0.5, 1.01, nan}},
      {"bottom_exclusion", &RegimeCriteria::bottom_exclusion, {-1e-3, nan, inf}},
      {"min_speed", &RegimeCriteria::min_speed, {0.0, -1e-3, nan, inf}},
  };
  for (const Bad& b : bad) {
    for (const double value : b.values) {
      RegimeCriteria c;
      c.*b.member = value;
      try {
        validate(c);
        ADD_FAILURE() << b.field << " = " << value << " was accepted";
      } catch (const ParameterError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find(b.field), std::string::npos) << what;
        EXPECT_NE(what.find("allowed"), std::string::npos) << what;
      }
      // classify validates too
      const std::vector<KinematicsSample> one(1);
      EXPECT_THROW(classify(one, kH, false, true, c), ParameterError) << b.field << " = " << value;
    }
  }
}

TEST(RegimeValidation, RefusesEmptySamplesAndBadBedDepth) {
  const auto s = TanhCurve{0.3, 0.02}.to_depth(kH, 1000);
  auto message = [&](const std::vector<KinematicsSample>& samples, double H, RegimeCriteria c = RegimeCriteria{}) {
    try {
      classify(samples, H, false, true, c);
    } catch (const ParameterError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_NE(message({}, kH).find("samples"), std::string::npos) << message({}, kH);
  for (const double H : {0.0, -0.5, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()})
    EXPECT_NE(message(s, H).find("bed_depth"), std::string::npos) << "H = " << H << ": " << message(s, H);
  RegimeCriteria deep;
  deep.bottom_exclusion = kH;  // nothing left above the floor zone
  EXPECT_NE(message(s, kH, deep).find("bottom_exclusion"), std::string::npos) << message(s, kH, deep);

  auto nan_sample = s;
  nan_sample[10].velocity = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message(nan_sample, kH).find("sample 10"), std::string::npos) << message(nan_sample, kH);
  auto backwards = s;
  std::swap(backwards[20].time, backwards[21].time);
  EXPECT_NE(message(backwards, kH).find("time order"), std::string::npos) << message(backwards, kH);
  EXPECT_EQ(message(s, kH), "(accepted)");
}

}  // namespace
}  // namespace qs
