// World set-up: validation of the spec, the mixed pair coefficients and the time step.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "sim/ranges.h"
#include "sim/restitution.h"
#include "sim/world.h"

namespace qs {

namespace {
std::string fmt_g(double v) { return format_number(v); }
void refuse(const std::string& key, double value, const std::string& allowed) { refuse_range(key, value, allowed); }
}  // namespace

template <int D, class T>
void World<D, T>::validate_and_build(const WorldSpec<D>& spec) {
  cfg_ = spec.config;
  materials_ = spec.materials;
  nmat_ = static_cast<int>(materials_.size());
  if (nmat_ == 0) throw ParameterError("materials: at least one material is required");
  if (nmat_ > 255) throw ParameterError("materials: at most 255 materials are allowed");

  // which materials are used by particles (need a density) and by walls
  std::vector<bool> used_by_particle(nmat_, false);
  for (const auto& ps : spec.particles)
    if (ps.material >= 0 && ps.material < nmat_) used_by_particle[ps.material] = true;
  for (int m = 0; m < nmat_; ++m)
    validate_material(materials_[m], "material '" + materials_[m].name + "'", used_by_particle[m]);

  // options
  check_range("skin", cfg_.skin, ranges::skin);
  if (cfg_.dt.mode == TimeStepMode::fixed)
    check_range("dt", cfg_.dt.value, ranges::dt);
  else
    check_range("dt_fraction", cfg_.dt.value, ranges::dt_fraction);
  if (cfg_.dt.mode == TimeStepMode::contact) check_range("dt_impact_speed", cfg_.dt.impact_speed, ranges::impact_speed);
  check_range("tangential_damping_ratio", cfg_.tangential_damping_ratio, ranges::tangential_damping_ratio);
  if (!(cfg_.linear_kt_ratio >= 0)) refuse("linear_kt_ratio", cfg_.linear_kt_ratio, ">= 0");
  if (!(cfg_.linear_kn >= 0)) refuse("linear_kn", cfg_.linear_kn, ">= 0 (N/m; 0 = derived)");
  if (!(cfg_.linear_v_ref > 0)) refuse("linear_v_ref", cfg_.linear_v_ref, "> 0 (m/s)");
  check_range("background_damping", cfg_.background_damping, ranges::background_damping);
  if (!(cfg_.max_overlap_fraction > 0 && cfg_.max_overlap_fraction < 1))
    refuse("max_overlap_fraction", cfg_.max_overlap_fraction, "0 < f < 1");
  if (cfg_.reorder_every < 0) refuse("reorder_every", cfg_.reorder_every, ">= 0");
  if (cfg_.energy_check_every < 0 || cfg_.energy_check_every > ranges::kMaxEnergyCheckEvery)
    refuse("energy_check_every", cfg_.energy_check_every, "0 .. " + std::to_string(ranges::kMaxEnergyCheckEvery));
  if (cfg_.sleep.enabled) {
    const SleepConfig& z = cfg_.sleep;
    if (!(z.awake_distance > 0)) refuse("sleep.awake_distance", z.awake_distance, "> 0 (m)");
    check_range("sleep.speed", z.speed, ranges::sleep_speed);
    if (z.check_every < 1) refuse("sleep.check_every", z.check_every, ">= 1");
    if (z.quiet_checks < 1 || z.quiet_checks > 60000) refuse("sleep.quiet_checks", z.quiet_checks, "1 .. 60000");
  }
  if (!(cfg_.energy_growth_tolerance > 0)) refuse("energy_growth_tolerance", cfg_.energy_growth_tolerance, "> 0");
  if (!(cfg_.large_radius_factor >= 1)) refuse("large_radius_factor", cfg_.large_radius_factor, ">= 1");
  if (cfg_.threads < 1) refuse("threads", cfg_.threads, ">= 1");
  if (cfg_.parallel_grain < 1 || cfg_.parallel_grain > ranges::kMaxParallelGrain)
    refuse("parallel_grain", cfg_.parallel_grain,
           "1 .. " + std::to_string(ranges::kMaxParallelGrain) + " (particles per thread)");
  for (int d = 0; d < D; ++d)
    if (!std::isfinite(cfg_.gravity[d])) refuse("gravity", cfg_.gravity[d], "finite (m/s^2)");

  // particles
  const std::size_t n = spec.particles.size();
  if (n == 0) throw ParameterError("particles: at least one particle is required");
  if (n >= std::numeric_limits<std::uint32_t>::max() / 4) throw ParameterError("particles: too many particles");
  p_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto& ps = spec.particles[i];
    const std::string where = "particle " + std::to_string(i);
    if (ps.material < 0 || ps.material >= nmat_)
      throw ParameterError(where + ": material = " + std::to_string(ps.material) + " is out of range; allowed: 0.." +
                           std::to_string(nmat_ - 1));
    if (!(ps.radius > 0) || !std::isfinite(ps.radius)) refuse(where + ": radius", ps.radius, "> 0 (m)");
    for (int d = 0; d < D; ++d) {
      if (!std::isfinite(ps.x[d])) refuse(where + ": position", ps.x[d], "finite (m)");
      if (!std::isfinite(ps.v[d])) refuse(where + ": velocity", ps.v[d], "finite (m/s)");
    }
    const double rho = materials_[ps.material].rho;
    const double m = sphere_mass(ps.radius, rho);
    p_.id[i] = static_cast<std::uint32_t>(i);
    p_.type[i] = static_cast<std::uint8_t>(ps.material);
    p_.radius[i] = static_cast<T>(ps.radius);
    p_.mass[i] = static_cast<T>(m);
    p_.inv_mass[i] = static_cast<T>(1.0 / m);
    p_.inv_inertia[i] = static_cast<T>(1.0 / (0.4 * m * ps.radius * ps.radius));
    for (int d = 0; d < D; ++d) {
      p_.x[d][i] = static_cast<T>(ps.x[d]);
      p_.v[d][i] = static_cast<T>(ps.v[d]);
      p_.x_build[d][i] = p_.x[d][i];
    }
    for (int r = 0; r < R; ++r) {
      p_.w[r][i] = static_cast<T>(ps.w[r]);
    }
  }

  // walls
  for (std::size_t k = 0; k < spec.walls.size(); ++k) {
    const auto& ws = spec.walls[k];
    const std::string where = "wall '" + ws.name + "'";
    if (ws.material < 0 || ws.material >= nmat_)
      throw ParameterError(where + ": material = " + std::to_string(ws.material) + " is out of range; allowed: 0.." +
                           std::to_string(nmat_ - 1));
    double len = 0;
    for (int d = 0; d < D; ++d) len += ws.normal[d] * ws.normal[d];
    len = std::sqrt(len);
    if (!(len > 0) || !std::isfinite(len)) refuse(where + ": |normal|", len, "a non-zero finite vector");
    Wall<D> w{ws.point, ws.normal, ws.material, ws.name};
    for (int d = 0; d < D; ++d) w.normal[d] /= len;
    walls_.push_back(w);
  }
  contacts_.init(n, walls_.size(), cfg_.rolling);
  wall_force_.assign(walls_.size(), {});

  for (int d = 0; d < D; ++d) gravity_[d] = static_cast<T>(cfg_.gravity[d]);

  // size classes: large particles are searched outside the cell grid
  search_.classify(p_.radius, cfg_.large_radius_factor);

  // reference height for the gravitational energy: below every particle and wall contact
  double lo = std::numeric_limits<double>::max();
  for (std::size_t i = 0; i < n; ++i) lo = std::min(lo, static_cast<double>(p_.x[1][i] - p_.radius[i]));
  pe_ref_height_ = lo;
}

template <int D, class T>
void World<D, T>::build_coeffs() {
  // mean radius and mass per material (for the linear law's derived stiffness)
  std::vector<double> rsum(nmat_, 0), count(nmat_, 0);
  for (std::size_t i = 0; i < p_.size(); ++i) {
    rsum[p_.type[i]] += p_.radius[i];
    count[p_.type[i]] += 1;
  }
  coeffs_.assign(static_cast<std::size_t>(nmat_) * nmat_, PairCoeffs<T>{});
  for (int a = 0; a < nmat_; ++a)
    for (int b = 0; b < nmat_; ++b) {
      const Material &A = materials_[a], &B = materials_[b];
      PairCoeffs<T> c;
      const double Eeff = effective_modulus(A, B), Geff = effective_shear_modulus(A, B);
      const double e = std::sqrt(A.restitution * B.restitution);
      c.E_eff = static_cast<T>(Eeff);
      c.mu = static_cast<T>(mixed_friction(A.friction, B.friction));
      c.mu_roll = static_cast<T>(mixed_friction(A.rolling_friction, B.rolling_friction));
      c.tdr = static_cast<T>(cfg_.tangential_damping_ratio);
      c.alpha = static_cast<T>(alpha_for_restitution(cfg_.normal, e));
      if (cfg_.normal == NormalLaw::hertz) {
        c.kt_factor = static_cast<T>(4.0 * Geff / Eeff);
      } else {
        c.kt_factor = static_cast<T>(cfg_.linear_kt_ratio);
        double kn = cfg_.linear_kn;
        if (kn == 0) {
          // match the undamped linear duration pi sqrt(m*/k_n) to Hertz' at linear_v_ref, for
          // mean-size particles of the pair (b a wall material when it has no particles: m* = m_a)
          const double ra = count[a] ? rsum[a] / count[a] : 0, rb = count[b] ? rsum[b] / count[b] : 0;
          double meff, Reff;
          if (ra > 0 && rb > 0) {
            const double ma = sphere_mass(ra, A.rho), mb = sphere_mass(rb, B.rho);
            meff = ma * mb / (ma + mb);
            Reff = ra * rb / (ra + rb);
          } else if (ra > 0 || rb > 0) {
            const double r = ra > 0 ? ra : rb;
            meff = sphere_mass(r, ra > 0 ? A.rho : B.rho);
            Reff = r;
          } else {
            continue;  // pair never used
          }
          const double tc = hertz_contact_duration(meff, Reff, Eeff, cfg_.linear_v_ref);
          kn = meff * (std::numbers::pi / tc) * (std::numbers::pi / tc);
        }
        c.kn = static_cast<T>(kn);
      }
      coeffs_[a * nmat_ + b] = c;
    }
  // only what the scene needs: no friction anywhere (walls included) means no tangential force,
  // no torque and no spin to integrate
  frictionless_ = cfg_.skip_frictionless && std::all_of(coeffs_.begin(), coeffs_.end(), [&](const PairCoeffs<T>& c) {
                    return c.mu == 0 && (!cfg_.rolling || c.mu_roll == 0);
                  });
}

template <int D, class T>
void World<D, T>::choose_time_step() {
  // smallest radius per particle material
  std::vector<double> rmin(nmat_, std::numeric_limits<double>::max());
  for (std::size_t i = 0; i < p_.size(); ++i)
    rmin[p_.type[i]] = std::min(rmin[p_.type[i]], static_cast<double>(p_.radius[i]));
  std::vector<std::size_t> count(nmat_, 0);
  for (std::size_t i = 0; i < p_.size(); ++i) ++count[p_.type[i]];
  auto present = [&](int m) { return rmin[m] < std::numeric_limits<double>::max(); };
  auto mass = [&](int m) { return sphere_mass(rmin[m], materials_[m].rho); };

  limits_ = {};
  limits_.rayleigh_min = std::numeric_limits<double>::max();
  std::string rayleigh_who;
  for (int m = 0; m < nmat_; ++m) {
    if (!present(m)) continue;
    const Material& M = materials_[m];
    const double tR = rayleigh_time(rmin[m], M.rho, M.E, M.nu);
    if (tR < limits_.rayleigh_min) {
      limits_.rayleigh_min = tR;
      rayleigh_who = "Rayleigh time of material '" + M.name + "' at r = " + fmt_g(rmin[m]) + " m";
    }
  }

  // shortest contact duration over the pairs that can occur (particle-particle and -wall)
  const double v = cfg_.dt.impact_speed;
  limits_.contact_min = std::numeric_limits<double>::max();
  double lin_limit = std::numeric_limits<double>::max();
  std::string lin_who;
  auto consider = [&](int a, int b, double meff, double Reff, const std::string& who) {
    const PairCoeffs<T>& c = coeffs_[a * nmat_ + b];
    double tc;
    if (cfg_.normal == NormalLaw::hertz) {
      tc = hertz_contact_duration(meff, Reff, c.E_eff, v);
    } else {
      tc = std::numbers::pi * std::sqrt(meff / static_cast<double>(c.kn));
      const double lim = 2.0 * std::sqrt(meff / static_cast<double>(c.kn));
      if (lim < lin_limit) {
        lin_limit = lim;
        lin_who = "2 sqrt(m*/k_n) of " + who;
      }
    }
    limits_.contact_min = std::min(limits_.contact_min, tc);
  };
  for (int a = 0; a < nmat_; ++a) {
    if (!present(a)) continue;
    for (int b = a; b < nmat_; ++b)
      if (present(b) && (b != a || count[a] > 1)) {  // a pair of one material needs two particles of it
        const double ma = mass(a), mb = mass(b);
        consider(a, b, ma * mb / (ma + mb), rmin[a] * rmin[b] / (rmin[a] + rmin[b]),
                 "pair '" + materials_[a].name + "'-'" + materials_[b].name + "'");
      }
    for (const Wall<D>& w : walls_)
      consider(a, w.material, mass(a), rmin[a], "'" + materials_[a].name + "'-wall '" + w.name + "'");
  }
  if (limits_.contact_min == std::numeric_limits<double>::max()) limits_.contact_min = limits_.rayleigh_min;

  if (cfg_.normal == NormalLaw::hertz) {
    limits_.dt_limit = limits_.rayleigh_min;
    limits_.limit_reason = rayleigh_who;
  } else {
    limits_.dt_limit = lin_limit;
    limits_.limit_reason = lin_who;
  }
  // the dashpots shorten the stable step (timestep.h), normal and tangential, of the most damped
  // pair that can occur: z_n = alpha / 2; the tangential oscillator (stiffness k_t = kt_factor S_n,
  // mass m* / 3.5 with the spheres' rotation, dashpot tdr eta_n) has z_t = tdr alpha sqrt(3.5) / (2 sqrt(kt_factor))
  double factor = 1, zn = 0, zt = 0;
  for (int a = 0; a < nmat_; ++a)
    for (int b = 0; b < nmat_; ++b) {
      if (!present(a) && !present(b)) continue;
      const PairCoeffs<T>& c = coeffs_[a * nmat_ + b];
      const double z_n = 0.5 * static_cast<double>(c.alpha);
      const double kt = static_cast<double>(c.kt_factor);
      const double z_t = kt > 0 ? static_cast<double>(c.tdr) * z_n * std::sqrt(3.5 / kt) : 0.0;
      const double f = std::min(damped_step_factor(z_n), damped_step_factor(z_t));
      if (f < factor) {
        factor = f;
        zn = z_n;
        zt = z_t;
      }
    }
  if (factor < 1) {
    limits_.dt_limit *= factor;
    limits_.limit_reason += ", times the damping factor " + fmt_g(factor) +
                            " = sqrt(1 + z^2) - z of the dashpots (z_n = " + fmt_g(zn) + ", z_t = " + fmt_g(zt) + ")";
  }

  switch (cfg_.dt.mode) {
    case TimeStepMode::fixed:
      dt_ = cfg_.dt.value;
      break;
    case TimeStepMode::rayleigh:
      dt_ = cfg_.dt.value * limits_.rayleigh_min;
      break;
    case TimeStepMode::contact:
      dt_ = cfg_.dt.value * limits_.contact_min;
      break;
  }
  if (dt_ > limits_.dt_limit && !cfg_.dt.allow_unstable) {
    throw ParameterError("dt = " + fmt_g(dt_) + " s is above the stability limit " + fmt_g(limits_.dt_limit) + " s (" +
                         limits_.limit_reason + "); allowed: 0 < dt <= " + fmt_g(limits_.dt_limit) +
                         " s, e.g. dt_fraction = 0.2 of the Rayleigh time");
  }
}

#define QS_WORLD_SETUP(T)                                                  \
  template void World<2, T>::validate_and_build(const WorldSpec<2>& spec); \
  template void World<2, T>::build_coeffs();                               \
  template void World<2, T>::choose_time_step();
QS_WORLD_SETUP(double)
QS_WORLD_SETUP(float)

}  // namespace qs
