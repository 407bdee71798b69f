#pragma once
// Regime classifier: which of the paper's three regimes (../shared/PHYSICS.md, "What the paper
// reports") one run of the intruder shows, from its kinematics samples and the run's stop state.
//
// Design note: a pure function of the samples (no I/O, no simulator state), so the same rules
// classify a live run, an HDF5 file read back, or a synthetic curve in a test. The stop state
// (arrested / reached the bottom) is the caller's: its stop rules already decided it, and the
// classifier does not second-guess them. Rules, in this order:
//  1. arrested -> Regime::arrested (regime 1: halts before the bottom).
//  2. reached_bottom -> look for a terminal-velocity plateau at the end of the descent. Only the
//     samples before the intruder first gets deeper than H - bottom_exclusion are considered (the
//     floor is felt below that; in a run that sinks monotonically these are exactly the samples
//     with depth <= H - bottom_exclusion, and later samples, e.g. of a bounce, are never used).
//     Starting from the last considered sample, a suffix is extended backwards, one sample at a
//     time, as long as max(v) - min(v) <= 2 plateau_tolerance mean(v) over the suffix (running
//     min/max/sum: O(n)); the first sample that breaks it ends the extension. If the suffix spans
//     a depth interval (its last depth minus its first) >= plateau_fraction H and mean(v) >=
//     min_speed -> Regime::terminal_velocity (regime 3), v_terminal = mean(v) over the suffix
//     (the plain mean of the samples: they are assumed evenly spaced in time, as recorded).
//     Otherwise, if that final speed (the suffix's mean) is below (1 - 2 plateau_tolerance) times
//     the peak speed of the considered samples -> Regime::decelerating: it reached the floor slowing
//     down from an earlier peak, neither at a terminal velocity nor accelerating (a deeper bed would
//     tell whether it arrests or settles to a plateau; not one of the paper's three regimes).
//     Otherwise -> Regime::accelerating (regime 2: accelerating all the way down).
//  3. neither -> Regime::undetermined (the time limit stopped the run).
// z_max (largest depth) and v_peak (largest downward velocity) are over all samples, in every
// regime. Bad input is refused with ParameterError: criteria out of range, no samples, H not
// finite and > 0, bottom_exclusion >= H, a non-finite time, depth or velocity, time going back.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sim/frame.h"

namespace qs {

enum class Regime { arrested, terminal_velocity, accelerating, decelerating, undetermined };

/// "arrested", "terminal-velocity", "accelerating", "decelerating", "undetermined".
const char* regime_name(Regime);

/// The regime named by regime_name(), or nullopt for any other text.
std::optional<Regime> parse_regime(std::string_view name);

struct RegimeCriteria {
  double plateau_tolerance = 0.05;  // relative: a plateau is where max(v) - min(v) <= 2 * tol * mean(v)
  double plateau_fraction = 0.3;    // the plateau must span at least this fraction of the bed depth H
  double bottom_exclusion = 0.0;    // m: samples deeper than (H - bottom_exclusion) are ignored (the floor is felt
                                    // there); runs pass floor_zone(largest grain, R)
  double min_speed = 1e-3;          // m/s: a plateau slower than this is not a terminal velocity
};

/// The floor zone: the gap between the intruder's surface and the floor within which the floor is
/// felt, the intruder's radius R plus 3 of the bed's largest grains d_p (1 + spread). The runs'
/// classifier ignores the samples there (bottom_exclusion = floor_zone(largest grain, R)), and an
/// overlap failure with the intruder inside it is the floor impact (app/experiment.h), so a run that
/// ends at the impact and one that reaches the floor softly are classified from the same samples.
/// The 8k map's 15 impacts (E x 0.01, 2026-12-17) came at gaps of 5.6-26.5 mm, 1.0-4.8 grains:
/// 3 grains alone (16.5 mm) missed five at zeta = 3-5 (16.7-26.5 mm, 1.0-1.35 d_i), whose floor
/// column is about an intruder size tall; R + 3 grains is 24-29 mm there. A crush mid-bed is far above.
inline constexpr double kFloorZoneGrains = 3.0;
inline double floor_zone(double largest_grain, double intruder_radius) {
  return intruder_radius + kFloorZoneGrains * largest_grain;
}

/// Throws ParameterError naming the field and the allowed range: plateau_tolerance in (0, 1),
/// plateau_fraction in (0, 1], bottom_exclusion >= 0 (finite), min_speed > 0 (finite).
void validate(const RegimeCriteria&);

struct RegimeResult {
  Regime regime = Regime::undetermined;
  double z_max = 0;          // m, the largest depth reached
  double v_peak = 0;         // m/s, the largest downward speed
  double v_terminal = 0;     // m/s, mean speed over the plateau (terminal_velocity only, else 0)
  double plateau_start = 0;  // m, depth where the plateau starts (terminal_velocity only)
  double plateau_end = 0;    // m, depth where it ends
  std::string reason;        // one sentence: why this regime (for logs and the HDF5 file)
};

/// samples: in time order. bed_depth H: m, distance from the free surface to where the intruder
/// touches the floor. arrested / reached_bottom: the run's stop state as the caller's stop rules
/// saw it. Validates `c` and the input (see the note above); O(n).
RegimeResult classify(const std::vector<KinematicsSample>& samples, double bed_depth, bool arrested,
                      bool reached_bottom, const RegimeCriteria& c);

/// The arrest rule (the run's stop rule and the LAMMPS import's), on samples in time order: true when
/// the samples of the trailing window [t_last - time, t_last] (the window covered: an earlier sample
/// at or before its start exists, and is included) stay within a depth range of at most
/// speed x time, i.e. the intruder's mean speed over the window is below `speed`. A rattle at a fixed
/// depth (a soft contact vibrating at a few mm/s, net displacement about a micron) is at rest; a creep
/// at `speed` or faster is not. The caller applies it only after the intruder first moved (a sample
/// at |v| >= speed). O(window samples).
bool at_rest(const std::vector<KinematicsSample>& samples, double speed, double time);

}  // namespace qs
