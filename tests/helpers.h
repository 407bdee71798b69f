#pragma once
// Shared scene builders for the verification tests.
#include <cmath>
#include <numbers>

#include "sim/world.h"
#include "tests/closed_forms.h"

namespace qs::test {

// The paper's materials (../shared/PHYSICS.md): bed E = 3.37 GPa, nu = 0.15; intruder steel-like.
inline Material bed_material(double rho = 49.0, double e = 0.5, double mu = 0.5) {
  return Material{"bed", 3.37e9, 0.15, rho, e, mu, 0.0};
}
inline Material intruder_material(double e = 0.5, double mu = 0.5) {
  return Material{"intruder", 210e9, 0.3, 4900.0, e, mu, 0.0};
}

using cf::sphere_mass;  // the closed form (tests/closed_forms.h), independent of sim/

inline SimConfig<2> no_gravity(NormalLaw law = NormalLaw::hertz) {
  SimConfig<2> c;
  c.normal = law;
  c.gravity = {0.0, 0.0};
  return c;
}

/// Two particles approaching head-on along x with relative speed v; returns the spec.
inline WorldSpec<2> binary_collision(const Material& a, const Material& b, double ra, double rb, double v,
                                     NormalLaw law) {
  WorldSpec<2> s;
  s.config = no_gravity(law);
  s.materials = {a, b};
  const double gap = 1e-6;
  ParticleSpec<2> p, q;
  p.x = {0.0, 0.0};
  p.radius = ra;
  p.material = 0;
  p.v = {0.5 * v, 0.0};
  q.x = {ra + rb + gap, 0.0};
  q.radius = rb;
  q.material = 1;
  q.v = {-0.5 * v, 0.0};
  s.particles = {p, q};
  return s;
}

}  // namespace qs::test
