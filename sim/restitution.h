#pragma once
// Calibration of the normal damping coefficient against the two-body problem.
//
// With eta_n = alpha sqrt(m* S_n), both normal laws give a restitution coefficient that is
// independent of the impact speed: scaled to unit impact speed, the collision obeys
//   Hertz:  x'' = -x^{3/2} - alpha sqrt(3/2) x^{1/4} x'      (x(0) = 0, x'(0) = 1)
//   linear: x'' = -x - alpha x'
// with the total force clamped at zero (no attraction), exactly as the simulator does. Textbook
// closed forms (e.g. alpha = -2 sqrt(5/6) ln e / sqrt(ln^2 e + pi^2) for Hertz, as in LIGGGHTS)
// only approximate e; here e(alpha) is computed by integrating the scaled equation accurately and
// inverted by bisection, so a binary collision rebounds with the requested e.
//
// The integrator and the root finder are sim's one RK4 step (sim/numerics/ode.h) and bisection
// (sim/numerics/roots.h), which the model uses too; alpha's last bits set every DEM trajectory, so
// this file keeps their exact call sequence (step 2e-5, bisection from [0, hi], 60 halvings or a
// relative 1e-12) and the pinned state hashes stay as they are.

#include "sim/contact_laws.h"

namespace qs {

/// Rebound ratio of the scaled two-body collision for damping coefficient alpha.
double restitution_for_alpha(NormalLaw law, double alpha);
/// Damping coefficient alpha giving restitution e in (0, 1]; e = 1 gives 0. Cached.
double alpha_for_restitution(NormalLaw law, double e);
/// Scaled contact duration (time from touch to separation) for the given alpha.
double scaled_contact_duration(NormalLaw law, double alpha);

}  // namespace qs
