#pragma once
// The one ODE integrator of sim/: the classical fourth-order Runge-Kutta step (RK4) for a
// second-order equation x'' = a(x, x'). It serves the restitution calibration
// (sim/restitution.cpp: fixed steps through the scaled two-body collision) and the analytic model
// (sim/model/penetration.cpp: adaptive steps, the error estimated by step doubling) and, through
// the model, the fits (sim/model/fit.cpp).
//
// Design note: one step, the step-size control is the caller's. Own code, not a library's
// (Boost.Odeint, GSL): the calibration's alpha sets the last bits of every DEM trajectory, and it
// is reproduced exactly only by these operations in this order (the project builds with
// -ffp-contract=off, so no FMA is formed); a library's step would change every pinned state hash.

namespace qs::numerics {

/// The state of x'' = a(x, v): position x and velocity v = x'.
struct State2 {
  double x, v;
};

/// One RK4 step of length h from y for x'' = accel(x, v) (accel: double(double x, double v)).
template <class Accel>
State2 rk4_step(Accel&& accel, State2 y, double h) {
  const double x = y.x, v = y.v;
  const double k1x = v, k1v = accel(x, v);
  const double k2x = v + 0.5 * h * k1v, k2v = accel(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
  const double k3x = v + 0.5 * h * k2v, k3v = accel(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
  const double k4x = v + h * k3v, k4v = accel(x + h * k3x, v + h * k3v);
  return {x + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x), v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)};
}

}  // namespace qs::numerics
