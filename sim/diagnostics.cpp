#include "sim/diagnostics.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "sim/world.h"

namespace qs {

namespace {
std::string fmt_g(double v) { return format_number(v); }

// "the time step is within its stability limit (dt = ..., F of the limit ...)": the first half of a
// cause when the step is not to blame
std::string within_limit(double dt, const StepLimits& lim) {
  return "the time step is within its stability limit (dt = " + fmt_g(dt) + " s, " + fmt_g(dt / lim.dt_limit) +
         " of the limit " + fmt_g(lim.dt_limit) + " s)";
}

// What was seen at a non-finite value or an energy growth with the step within its limit: the
// particle's contacts and the deepest overlap of the system, and from them the likely cause: a
// contact too soft for its load (an overlap over half the failure limit, the softer material named),
// else neither the step nor an overlap, so a value or force from outside the contact laws.
template <class T>
std::string seen_within_limit(const Particles<2, T>& p, const ContactList<2, T>& cl, const std::vector<Wall<2>>& walls,
                              const std::vector<Material>& materials, double max_overlap_fraction, std::size_t slot,
                              std::size_t contacts_of_slot) {
  std::string out = "; seen at this step: particle " + std::to_string(p.id[slot]) + " has " +
                    std::to_string(contacts_of_slot) + " contact" + (contacts_of_slot == 1 ? "" : "s");
  const WorstOverlap<T> w = worst_overlap(p, cl, walls, T(0));
  if (!w.found)
    return out +
           ", no contact overlaps; likely cause: neither the step nor an overlap, so a value or "
           "force from outside the contact laws (an input, a drive or a velocity set by hand)";
  const Material& a = materials[p.type[w.i]];
  const Material& b = materials[w.wall ? walls[w.j].material : p.type[w.j]];
  const Material& soft = b.E < a.E ? b : a;
  out += ", the deepest overlap is " + fmt_g(static_cast<double>(w.ratio)) + " of the smaller radius (particle " +
         std::to_string(p.id[w.i]) + " and " +
         (w.wall ? "wall '" + walls[w.j].name + "'" : "particle " + std::to_string(p.id[w.j])) + ", material '" +
         soft.name + "', E = " + fmt_g(soft.E) + " Pa)";
  if (static_cast<double>(w.ratio) > 0.5 * max_overlap_fraction)
    return out + "; likely cause: a contact too soft for the load or impact it carries (material '" + soft.name +
           "': a soft intruder or a crushed grain)";
  return out + ", below half the limit max_overlap_fraction = " + fmt_g(max_overlap_fraction) +
         "; likely cause: neither the step nor an overlap, so a value or force from outside the contact laws (an "
         "input, a drive or a velocity set by hand)";
}
}  // namespace

template <class T>
EnergyReport energy_of(const Particles<2, T>& p, const ContactList<2, T>& cl, const std::vector<Wall<2>>& walls,
                       const PairCoeffs<T>* coeffs, int nmat, NormalLaw law, const VecD<2>& gravity, double pe_zero) {
  EnergyReport rep;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double m = p.mass[i];
    double v2 = 0, pe = 0;
    for (int d = 0; d < 2; ++d) {
      v2 += double(p.v[d][i]) * p.v[d][i];
      pe -= m * gravity[d] * (d == 1 ? double(p.x[d][i]) - pe_zero : double(p.x[d][i]));
    }
    rep.kinetic += 0.5 * m * v2;
    rep.rotational += 0.5 * double(p.w[0][i]) * p.w[0][i] / p.inv_inertia[i];
    rep.gravitational += pe;
  }
  const auto& pair_xi = cl.pair_history().tangential;
  const auto& wall_xi = cl.wall_history().tangential;
  cl.for_each_touching(p, walls, [&](const Touch<T>& c) {
    const int mj = c.wall ? walls[c.j].material : p.type[c.j];
    const PairCoeffs<T>& cf = coeffs[p.type[c.i] * nmat + mj];
    const T xi = c.wall ? wall_xi[c.k] : pair_xi[c.k];
    T fe, S;
    if (law == NormalLaw::hertz) {
      HertzNormal<T>::eval(cf, c.reff, c.delta, fe, S);
      rep.elastic += HertzNormal<T>::energy(cf, c.reff, c.delta);
    } else {
      LinearNormal<T>::eval(cf, c.reff, c.delta, fe, S);
      rep.elastic += LinearNormal<T>::energy(cf, c.reff, c.delta);
    }
    rep.tangential += 0.5 * double(cf.kt_factor * S) * xi * xi;
  });
  return rep;
}

template <class T>
WorstOverlap<T> worst_overlap(const Particles<2, T>& p, const ContactList<2, T>& cl, const std::vector<Wall<2>>& walls,
                              T limit) {
  WorstOverlap<T> w;
  cl.for_each_touching(p, walls, [&](const Touch<T>& c) {
    const T rmin = c.wall ? p.radius[c.i] : std::min(p.radius[c.i], p.radius[c.j]);
    // relative to the smaller radius, compared without a division
    if (c.delta > w.ratio * rmin && c.delta > limit * rmin) w = {true, c.i, c.j, c.wall, c.delta / rmin};
  });
  return w;
}

// ---- the checks that stop a run

template <int D, class T>
void World<D, T>::fail(const std::string& kind, std::size_t slot, const std::string& msg) const {
  const std::int64_t id = slot < p_.size() ? static_cast<std::int64_t>(p_.id[slot]) : -1;
  throw NumericalFailure("step " + std::to_string(step_) + " (t = " + fmt_g(time_) + " s): " + msg, step_, id, kind);
}

template <int D, class T>
void World<D, T>::check_overlap_failure() {
  if (!over_) return;
  over_ = false;
  const WorstOverlap<T> w = worst_overlap(p_, contacts_, walls_, static_cast<T>(cfg_.max_overlap_fraction));
  if (!w.found) return;
  const std::string other = w.wall ? "wall '" + walls_[w.j].name + "'" : "particle " + std::to_string(p_.id[w.j]);
  // name what was seen: a step above its stability limit (allow_unstable), or, with the step within
  // it, a contact too soft for the load or impact it carries (the softer side's material named)
  std::string cause;
  if (dt_ > limits_.dt_limit) {
    cause = "likely cause: time step too large: dt = " + fmt_g(dt_) + " s is above the stability limit " +
            fmt_g(limits_.dt_limit) + " s (" + limits_.limit_reason + ")";
  } else {
    const Material& a = materials_[p_.type[w.i]];
    const Material& b = materials_[w.wall ? walls_[w.j].material : p_.type[w.j]];
    const Material& soft = b.E < a.E ? b : a;
    cause = within_limit(dt_, limits_) +
            ", so likely cause: a contact too soft for the load or impact it carries (material '" + soft.name +
            "', E = " + fmt_g(soft.E) + " Pa: a soft intruder or a crushed grain), or particles created overlapping";
  }
  fail("overlap", w.i,
       "particle " + std::to_string(p_.id[w.i]) + " overlaps " + other + " by " + fmt_g(w.ratio) +
           " of the smaller radius (limit max_overlap_fraction = " + fmt_g(cfg_.max_overlap_fraction) + "); " + cause);
}

template <int D, class T>
void World<D, T>::check_finite() {
  // name the origin: a non-finite position came from this step's drift, so look there first
  const std::size_t n = p_.size();
  std::size_t bad = n;
  for (std::size_t i = 0; i < n && bad == n; ++i)
    if (!std::isfinite(p_.x[0][i]) || !std::isfinite(p_.x[1][i])) bad = i;
  for (std::size_t i = 0; i < n && bad == n; ++i)
    if (!std::isfinite(p_.v[0][i]) || !std::isfinite(p_.v[1][i]) || !std::isfinite(p_.w[0][i])) bad = i;
  const std::size_t i = bad < n ? bad : 0;
  // the first non-finite value of that particle, named
  std::string what = "velocity or position";
  const std::pair<const char*, double> values[] = {
      {"x", p_.x[0][i]}, {"y", p_.x[1][i]}, {"vx", p_.v[0][i]}, {"vy", p_.v[1][i]}, {"omega", p_.w[0][i]}};
  for (const auto& [name, v] : values)
    if (!std::isfinite(v)) {
      what = std::string(name) + " = " + fmt_g(v);
      break;
    }
  // name what was seen: a step above its stability limit (allow_unstable), or, with the step
  // within it, the particle's contacts and the deepest overlap (seen_within_limit)
  const std::string cause = dt_ > limits_.dt_limit
                                ? "; likely cause: time step too large for this stiffness: dt = " + fmt_g(dt_) +
                                      " s is above the stability limit " + fmt_g(limits_.dt_limit) + " s (" +
                                      limits_.limit_reason + ")"
                                : "; " + within_limit(dt_, limits_) +
                                      seen_within_limit(p_, contacts_, walls_, materials_, cfg_.max_overlap_fraction, i,
                                                        contacts_of(p_.id[i]).count);
  fail("non-finite", i, "non-finite value of particle " + std::to_string(p_.id[i]) + " (" + what + ")" + cause);
}

template <int D, class T>
void World<D, T>::check_energy() {
  const double e = energy().conserved();
  if (!energy_ref_set_) {
    energy_ref_ = e;
    energy_ref_set_ = true;
    return;
  }
  if (e > energy_ref_ + cfg_.energy_growth_tolerance * std::max(std::abs(energy_ref_), 1e-300)) {
    // name the fastest particle: the usual seat of an instability
    std::size_t worst = 0;
    double kmax = -1;
    for (std::size_t i = 0; i < p_.size(); ++i) {
      const double k = p_.v[0][i] * p_.v[0][i] + p_.v[1][i] * p_.v[1][i];
      if (k > kmax) {
        kmax = k;
        worst = i;
      }
    }
    const std::string cause = dt_ > limits_.dt_limit
                                  ? "; likely cause: time step too large for this stiffness: dt = " + fmt_g(dt_) +
                                        " s is above the stability limit " + fmt_g(limits_.dt_limit) + " s (" +
                                        limits_.limit_reason + ")"
                                  : "; " + within_limit(dt_, limits_) +
                                        seen_within_limit(p_, contacts_, walls_, materials_, cfg_.max_overlap_fraction,
                                                          worst, contacts_of(p_.id[worst]).count);
    fail("energy-growth", worst,
         "total energy grew from " + fmt_g(energy_ref_) + " J to " + fmt_g(e) + " J (tolerance " +
             fmt_g(cfg_.energy_growth_tolerance) + " relative) in a system that cannot gain energy; fastest particle " +
             std::to_string(p_.id[worst]) + " at " + fmt_g(std::sqrt(kmax)) + " m/s" + cause);
  }
}

template <int D, class T>
EnergyReport World<D, T>::energy() const {
  return energy_of(p_, contacts_, walls_, coeffs_.data(), nmat_, cfg_.normal, cfg_.gravity, pe_ref_height_);
}

template <int D, class T>
std::size_t World<D, T>::contact_count() const {
  std::size_t c = 0;
  contacts_.for_each_touching(p_, walls_, [&](const Touch<T>&) { ++c; });
  return c;
}

template <int D, class T>
typename World<D, T>::ParticleContacts World<D, T>::contacts_of(std::uint32_t id) const {
  const std::size_t a = slot_of(id);
  ParticleContacts out;
  const double m = p_.mass[a];
  out.fx = double(forces_[a].fx) - m * (cfg_.gravity[0] - cfg_.background_damping * double(hot_[a].vx));
  out.fy = double(forces_[a].fy) - m * (cfg_.gravity[1] - cfg_.background_damping * double(hot_[a].vy));
  contacts_.for_each_touching(p_, walls_, [&](const Touch<T>& c) { out.count += c.i == a || (!c.wall && c.j == a); });
  return out;
}

#define QS_DIAGNOSTICS(T)                                                                                           \
  template EnergyReport energy_of<T>(const Particles<2, T>&, const ContactList<2, T>&, const std::vector<Wall<2>>&, \
                                     const PairCoeffs<T>*, int, NormalLaw, const VecD<2>&, double);                 \
  template WorstOverlap<T> worst_overlap<T>(const Particles<2, T>&, const ContactList<2, T>&,                       \
                                            const std::vector<Wall<2>>&, T);                                        \
  template void World<2, T>::fail(const std::string&, std::size_t, const std::string&) const;                       \
  template void World<2, T>::check_overlap_failure();                                                               \
  template void World<2, T>::check_finite();                                                                        \
  template void World<2, T>::check_energy();                                                                        \
  template EnergyReport World<2, T>::energy() const;                                                                \
  template std::size_t World<2, T>::contact_count() const;                                                          \
  template World<2, T>::ParticleContacts World<2, T>::contacts_of(std::uint32_t) const;
QS_DIAGNOSTICS(double)
QS_DIAGNOSTICS(float)

}  // namespace qs
