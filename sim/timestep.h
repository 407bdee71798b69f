#pragma once
// Characteristic times of a contact and the time-step rules built on them.
//
// Design note: the step is either given, or a stated fraction of the Rayleigh time of the
// lightest-softest particle type (the usual DEM rule, e.g. EDEM, LIGGGHTS), or of the shortest
// binary contact duration at a reference impact speed. The stability limit the simulator
// enforces is t_R for the Hertz law and 2/omega_max = 2 sqrt(m*/k_n) (the exact bound of the
// undamped Verlet oscillator) for the linear law, both times the damping factor
// sqrt(1 + z^2) - z of the most damped contact (damped_step_factor): a dashpot shortens the
// stable step of an explicit scheme, to dt < 2 (sqrt(1 + z^2) - z) / omega.

#include <cmath>
#include <numbers>

namespace qs {

/// Rayleigh time t_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766), G = E / (2 (1 + nu))
/// [Li, Xu & Thornton 2005, eq. 22].
inline double rayleigh_time(double R, double rho, double E, double nu) {
  const double G = E / (2 * (1 + nu));
  return std::numbers::pi * R * std::sqrt(rho / G) / (0.1631 * nu + 0.8766);
}

/// Hertz contact duration of an elastic collision at impact speed v:
/// t_c = 2.87 (m*^2 / (R* E*^2 v))^{1/5}  [Johnson, Contact Mechanics, eq. 11.24].
inline double hertz_contact_duration(double meff, double Reff, double Eeff, double v) {
  return 2.87 * std::pow(meff * meff / (Reff * Eeff * Eeff * v), 0.2);
}

/// Maximum Hertz overlap at impact speed v: delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^{2/5}.
inline double hertz_max_overlap(double meff, double Reff, double Eeff, double v) {
  return std::pow(15 * meff * v * v / (16 * Eeff * std::sqrt(Reff)), 0.4);
}

/// Static Hertz overlap under a load F: delta = (3 F / (4 E* sqrt(R*)))^{2/3}.
inline double hertz_static_overlap(double F, double Reff, double Eeff) {
  return std::pow(3 * F / (4 * Eeff * std::sqrt(Reff)), 2.0 / 3.0);
}

/// The explicit step of a damped oscillator x'' = -omega^2 x - 2 z omega x' (velocity Verlet
/// with the damping force from the half-step velocity, as the simulator does) is stable for
/// dt < 2 (sqrt(1 + z^2) - z) / omega: the undamped bound 2 / omega times this factor (1 at z = 0,
/// about 1 / (2 z) for z >> 1). z = eta_n / (2 sqrt(m* S_n)) = alpha / 2 for both normal laws
/// (contact_laws.h: eta_n = alpha sqrt(m* S_n)).
inline double damped_step_factor(double z) { return std::sqrt(1 + z * z) - z; }

enum class TimeStepMode {
  fixed,     // value = dt in seconds
  rayleigh,  // value = fraction of the smallest Rayleigh time
  contact,   // value = fraction of the shortest contact duration at impact_speed
};

struct TimeStepRule {
  TimeStepMode mode = TimeStepMode::rayleigh;
  double value = 0.2;           // seconds (fixed) or fraction (rayleigh, contact)
  double impact_speed = 1.0;    // m/s, for mode = contact
  bool allow_unstable = false;  // skip the stability check (to exercise failure detection)
};

}  // namespace qs
