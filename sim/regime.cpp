#include "sim/regime.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <sstream>

#include "sim/core.h"
#include "sim/ranges.h"

namespace qs {

namespace {

std::string fmt_g(double v) { return format_number(v); }
void refuse(const std::string& key, double value, const std::string& allowed) {
  refuse_range("regime." + key, value, allowed);
}

std::string percent(double fraction) { return fmt_g(100.0 * fraction) + " %"; }

}  // namespace

const char* regime_name(Regime r) {
  switch (r) {
    case Regime::arrested:
      return "arrested";
    case Regime::terminal_velocity:
      return "terminal-velocity";
    case Regime::accelerating:
      return "accelerating";
    case Regime::decelerating:
      return "decelerating";
    case Regime::undetermined:
      return "undetermined";
  }
  return "undetermined";
}

std::optional<Regime> parse_regime(std::string_view name) {
  for (Regime r :
       {Regime::arrested, Regime::terminal_velocity, Regime::accelerating, Regime::decelerating, Regime::undetermined})
    if (name == regime_name(r)) return r;
  return std::nullopt;
}

void validate(const RegimeCriteria& c) {
  check_range("regime.plateau_tolerance", c.plateau_tolerance, ranges::plateau_tolerance);
  check_range("regime.plateau_fraction", c.plateau_fraction, ranges::plateau_fraction);
  check_range("regime.bottom_exclusion", c.bottom_exclusion, ranges::bottom_exclusion);
  check_range("regime.min_speed", c.min_speed, ranges::min_speed);
}

RegimeResult classify(const std::vector<KinematicsSample>& samples, double bed_depth, bool arrested,
                      bool reached_bottom, const RegimeCriteria& c) {
  validate(c);
  if (samples.empty()) throw ParameterError("regime: samples is empty; at least one kinematics sample is required");
  if (!(bed_depth > 0) || !std::isfinite(bed_depth))
    refuse("bed_depth", bed_depth, "0 < bed_depth < inf (m, the bed depth H)");
  if (!(c.bottom_exclusion < bed_depth))
    throw ParameterError("regime.bottom_exclusion = " + fmt_g(c.bottom_exclusion) +
                         " m is out of range; allowed: bottom_exclusion < bed depth H = " + fmt_g(bed_depth) + " m");

  // One forward pass: validate, z_max, v_peak, and the end of the samples before the floor zone.
  const double z_floor = bed_depth - c.bottom_exclusion;
  const std::size_t n = samples.size();
  std::size_t considered = n;  // samples [0, considered) are above the floor zone
  RegimeResult r;
  r.z_max = samples[0].depth;
  r.v_peak = samples[0].velocity;
  for (std::size_t i = 0; i < n; ++i) {
    const KinematicsSample& s = samples[i];
    if (!std::isfinite(s.time) || !std::isfinite(s.depth) || !std::isfinite(s.velocity))
      throw ParameterError("regime: sample " + std::to_string(i) + " (step " + std::to_string(s.step) +
                           ") has a non-finite time, depth or velocity");
    if (i > 0 && s.time < samples[i - 1].time)
      throw ParameterError("regime: samples are not in time order (sample " + std::to_string(i) +
                           " at t = " + fmt_g(s.time) + " s follows t = " + fmt_g(samples[i - 1].time) + " s)");
    r.z_max = std::max(r.z_max, s.depth);
    r.v_peak = std::max(r.v_peak, s.velocity);
    if (considered == n && s.depth > z_floor) considered = i;
  }
  const std::string peak = "z_max = " + fmt_g(r.z_max) + " m, v_peak = " + fmt_g(r.v_peak) + " m/s";

  if (arrested) {
    r.regime = Regime::arrested;
    r.reason = "the intruder was arrested before the bottom (H = " + fmt_g(bed_depth) + " m) at " + peak;
    return r;
  }
  if (!reached_bottom) {
    r.regime = Regime::undetermined;
    r.reason =
        "the run stopped (time limit) neither arrested nor at the bottom (H = " + fmt_g(bed_depth) + " m), " + peak;
    return r;
  }

  r.regime = Regime::accelerating;
  if (considered == 0) {
    r.reason =
        "the intruder reached the bottom but no sample is shallower than H - bottom_exclusion = " + fmt_g(z_floor) +
        " m, so no terminal-velocity plateau was found";
    return r;
  }

  // The peak speed before the floor zone, and where it was.
  double peak_considered = samples[0].velocity, peak_depth = samples[0].depth;
  for (std::size_t i = 1; i < considered; ++i)
    if (samples[i].velocity > peak_considered) peak_considered = samples[i].velocity, peak_depth = samples[i].depth;

  // Backward scan: the longest suffix of [0, considered) that stays within the tolerance band.
  const double band = 2.0 * c.plateau_tolerance;
  const std::size_t last = considered - 1;
  double vmin = samples[last].velocity, vmax = vmin, sum = 0.0;
  std::size_t first = considered;  // the suffix is [first, considered); empty when first == considered
  for (std::size_t k = considered; k-- > 0;) {
    const double v = samples[k].velocity;
    const double lo = std::min(vmin, v), hi = std::max(vmax, v), s = sum + v;
    const double mean = s / static_cast<double>(considered - k);
    if (!(hi - lo <= band * mean)) break;
    vmin = lo;
    vmax = hi;
    sum = s;
    first = k;
  }
  const std::size_t count = considered - first;
  const double mean = count > 0 ? sum / static_cast<double>(count) : 0.0;
  const double start = count > 0 ? samples[first].depth : samples[last].depth;
  const double end = samples[last].depth;
  const double span = end - start;
  const double need = c.plateau_fraction * bed_depth;
  const std::string band_text = "within +-" + percent(c.plateau_tolerance) + " of its mean";

  if (span >= need && mean >= c.min_speed) {
    r.regime = Regime::terminal_velocity;
    r.v_terminal = mean;
    r.plateau_start = start;
    r.plateau_end = end;
    r.reason = "the intruder reached the bottom at a terminal velocity of " + fmt_g(mean) + " m/s, " + band_text +
               " from depth " + fmt_g(start) + " m to " + fmt_g(end) + " m (" + percent(span / bed_depth) +
               " of H = " + fmt_g(bed_depth) + " m, at least " + percent(c.plateau_fraction) + " required)";
  } else if (span >= need) {
    r.reason = "the intruder reached the bottom with a final speed plateau from depth " + fmt_g(start) + " m to " +
               fmt_g(end) + " m, but its mean speed " + fmt_g(mean) +
               " m/s is below min_speed = " + fmt_g(c.min_speed) + " m/s, so it is not a terminal velocity";
  } else if (count > 0 && mean < (1.0 - band) * peak_considered) {
    r.regime = Regime::decelerating;
    r.reason = "the intruder reached the bottom slowing down: its speed before the floor zone, " + fmt_g(mean) +
               " m/s, is " + percent(1.0 - mean / peak_considered) + " below its peak of " + fmt_g(peak_considered) +
               " m/s at depth " + fmt_g(peak_depth) + " m (more than " + percent(band) + "), and its final stretch " +
               band_text + " spans " + fmt_g(std::max(span, 0.0)) + " m, " + percent(std::max(span, 0.0) / bed_depth) +
               " of H = " + fmt_g(bed_depth) + " m, less than the required " + percent(c.plateau_fraction);
  } else {
    r.reason = "the intruder reached the bottom still accelerating: its final speed stretch " + band_text + " spans " +
               fmt_g(std::max(span, 0.0)) + " m, " + percent(std::max(span, 0.0) / bed_depth) +
               " of H = " + fmt_g(bed_depth) + " m, less than the required " + percent(c.plateau_fraction);
  }
  return r;
}

bool at_rest(const std::vector<KinematicsSample>& samples, double speed, double time) {
  if (samples.empty()) return false;
  const double start = samples.back().time - time;
  double lo = samples.back().depth, hi = lo;
  for (std::size_t k = samples.size(); k-- > 0;) {
    lo = std::min(lo, samples[k].depth);
    hi = std::max(hi, samples[k].depth);
    if (!(hi - lo <= speed * time)) return false;
    if (samples[k].time <= start) return true;  // the window is covered
  }
  return false;  // less than `time` of samples
}

}  // namespace qs
