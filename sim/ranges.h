#pragma once
// Allowed ranges of the simulator's inputs, declared once: sim/ validates its own spec with them
// (validate_material, World set-up, validate_bed) and the scene key table (app/scene_keys.cpp) refers to them for the
// keys that feed these fields, so a range is written in one place and shown by `quicksand keys`.
//
// Design note: a Range is an interval with open or closed ends (an infinite end is no bound), a
// symbol for the message ("E > 0", "0 < e <= 1") and a unit. Non-finite values are never inside.

#include <cmath>
#include <limits>
#include <string>

namespace qs {

struct Range {
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  double lo = -kInf, hi = kInf;
  bool lo_closed = true, hi_closed = true;
  const char* symbol = "";  // the quantity in the text, "" for none: "> 0 (m)"
  const char* unit = "";    // "" for none

  bool contains(double v) const {
    if (!std::isfinite(v)) return false;
    if (std::isfinite(lo) && (lo_closed ? v < lo : !(v > lo))) return false;
    if (std::isfinite(hi) && (hi_closed ? v > hi : !(v < hi))) return false;
    return true;
  }
  /// "E > 0 (Pa)", "-1 < nu < 0.5", "0 <= spread < 0.5", ">= 0 (1/s)", "finite".
  std::string text() const;
};

/// v > lo, v >= lo, lo < v <= hi, ...
constexpr Range above(double lo, const char* symbol = "", const char* unit = "") {
  return {lo, Range::kInf, false, true, symbol, unit};
}
constexpr Range at_least(double lo, const char* symbol = "", const char* unit = "") {
  return {lo, Range::kInf, true, true, symbol, unit};
}
constexpr Range between(double lo, bool lo_closed, double hi, bool hi_closed, const char* symbol = "",
                        const char* unit = "") {
  return {lo, hi, lo_closed, hi_closed, symbol, unit};
}

namespace ranges {
// Material (sim/material.h)
inline constexpr Range E = above(0, "E", "Pa");
inline constexpr Range nu = between(-1, false, 0.5, false, "nu");
inline constexpr Range rho = above(0, "rho", "kg/m^3");
inline constexpr Range restitution = between(0, false, 1, true, "e");
inline constexpr Range friction = at_least(0, "mu");
inline constexpr Range rolling_friction = at_least(0, "mu_r");
// SimConfig (sim/world.h) fields a scene sets
inline constexpr Range skin = above(0, "skin", "m");
inline constexpr Range dt = above(0, "", "s");  // a fixed time step
inline constexpr Range dt_fraction = between(0, false, 1, true, "fraction");
inline constexpr Range impact_speed = above(0, "", "m/s");
inline constexpr Range tangential_damping_ratio = at_least(0);
inline constexpr Range background_damping = at_least(0, "", "1/s");
inline constexpr Range sleep_speed = above(0, "", "m/s");   // SleepConfig::speed
inline constexpr int kMaxParallelGrain = 1'000'000'000;     // parallel_grain in [1, max]
inline constexpr int kMaxEnergyCheckEvery = 1'000'000'000;  // energy_check_every in [0, max]
// BedGenSpec (sim/bed.h): validate_bed
inline constexpr int kMinBedCount = 1, kMaxBedCount = 10'000'000;  // particles, count in [min, max]
inline constexpr Range bed_diameter = above(0, "", "m");
inline constexpr Range bed_spread = between(0, true, 0.5, false, "spread");
inline constexpr Range lattice_gap = at_least(0.001);
inline constexpr Range bed_speed = at_least(0, "", "m/s");
// RegimeCriteria (sim/regime.h)
inline constexpr Range plateau_tolerance = between(0, false, 1, false, "plateau_tolerance");
inline constexpr Range plateau_fraction = between(0, false, 1, true, "plateau_fraction");
inline constexpr Range bottom_exclusion = at_least(0, "bottom_exclusion", "m");
inline constexpr Range min_speed = above(0, "min_speed", "m/s");
}  // namespace ranges

/// Throws ParameterError "`key` = value is out of range; allowed: range.text()" unless r contains v.
void check_range(const std::string& key, double v, const Range& r);

}  // namespace qs
