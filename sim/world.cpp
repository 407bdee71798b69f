#include "sim/world.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <tuple>

#include "sim/restitution.h"

namespace qs {

namespace {

using Clock = std::chrono::steady_clock;

std::string fmt_g(double v) { return format_number(v); }
void refuse(const std::string& key, double value, const std::string& allowed) { refuse_range(key, value, allowed); }

// Scoped stage timer: adds the elapsed wall time to one stage slot.
struct StageTimer {
  double& slot;
  Clock::time_point t0 = Clock::now();
  ~StageTimer() { slot += std::chrono::duration<double>(Clock::now() - t0).count(); }
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// set-up

template <int D, class T>
World<D, T>::World(const WorldSpec<D>& spec) {
  validate_and_build(spec);
  build_coeffs();
  choose_time_step();
  acc_.assign(p_.size(), ForceAcc<T>{});
  refresh_kernel_view();
  neighbour_build(cfg_.reorder_every > 0);
  compute_forces(T(0), false);                      // forces at t = 0 for the first half kick; history untouched
  if (cfg_.energy_check_every > 0) check_energy();  // sets the reference energy
}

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
  if (!(cfg_.skin > 0) || !std::isfinite(cfg_.skin)) refuse("skin", cfg_.skin, "skin > 0 (m)");
  if (!(cfg_.dt.value > 0) || !std::isfinite(cfg_.dt.value))
    refuse(cfg_.dt.mode == TimeStepMode::fixed ? "dt" : "dt_fraction", cfg_.dt.value, "> 0");
  if (cfg_.dt.mode != TimeStepMode::fixed && cfg_.dt.value > 1)
    refuse("dt_fraction", cfg_.dt.value, "0 < fraction <= 1");
  if (cfg_.dt.mode == TimeStepMode::contact && !(cfg_.dt.impact_speed > 0))
    refuse("dt_impact_speed", cfg_.dt.impact_speed, "> 0 (m/s)");
  if (!(cfg_.tangential_damping_ratio >= 0)) refuse("tangential_damping_ratio", cfg_.tangential_damping_ratio, ">= 0");
  if (!(cfg_.linear_kt_ratio >= 0)) refuse("linear_kt_ratio", cfg_.linear_kt_ratio, ">= 0");
  if (!(cfg_.linear_kn >= 0)) refuse("linear_kn", cfg_.linear_kn, ">= 0 (N/m; 0 = derived)");
  if (!(cfg_.linear_v_ref > 0)) refuse("linear_v_ref", cfg_.linear_v_ref, "> 0 (m/s)");
  if (!(cfg_.background_damping >= 0)) refuse("background_damping", cfg_.background_damping, ">= 0 (1/s)");
  if (!(cfg_.max_overlap_fraction > 0 && cfg_.max_overlap_fraction < 1))
    refuse("max_overlap_fraction", cfg_.max_overlap_fraction, "0 < f < 1");
  if (cfg_.reorder_every < 0) refuse("reorder_every", cfg_.reorder_every, ">= 0");
  if (cfg_.energy_check_every < 0) refuse("energy_check_every", cfg_.energy_check_every, ">= 0");
  if (!(cfg_.energy_growth_tolerance > 0)) refuse("energy_growth_tolerance", cfg_.energy_growth_tolerance, "> 0");
  if (!(cfg_.large_radius_factor >= 1)) refuse("large_radius_factor", cfg_.large_radius_factor, ">= 1");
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
    const double m = 4.0 / 3.0 * std::numbers::pi * ps.radius * ps.radius * ps.radius * rho;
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
    Wall w{ws.point, ws.normal, ws.material, ws.name};
    for (int d = 0; d < D; ++d) w.normal[d] /= len;
    walls_.push_back(w);
  }
  wall_xi_.assign(n * walls_.size(), T(0));
  if (cfg_.rolling) wall_psi_.assign(n * walls_.size(), T(0));
  wall_force_.assign(walls_.size(), {});

  gravity_.resize(D);
  for (int d = 0; d < D; ++d) gravity_[d] = static_cast<T>(cfg_.gravity[d]);

  // size classes: large particles are searched outside the cell grid
  std::vector<T> rs(p_.radius);
  std::nth_element(rs.begin(), rs.begin() + rs.size() / 2, rs.end());
  const T median = rs[rs.size() / 2];
  large_.assign(n, 0);
  r_small_max_ = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (p_.radius[i] > static_cast<T>(cfg_.large_radius_factor) * median)
      large_[i] = 1;
    else
      r_small_max_ = std::max(r_small_max_, p_.radius[i]);
  }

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
      c.e = static_cast<T>(e);
      c.mu = static_cast<T>(std::sqrt(A.friction * B.friction));
      c.mu_roll = static_cast<T>(std::sqrt(A.rolling_friction * B.rolling_friction));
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
          auto mass = [](double r, double rho) { return 4.0 / 3.0 * std::numbers::pi * r * r * r * rho; };
          if (ra > 0 && rb > 0) {
            const double ma = mass(ra, A.rho), mb = mass(rb, B.rho);
            meff = ma * mb / (ma + mb);
            Reff = ra * rb / (ra + rb);
          } else if (ra > 0 || rb > 0) {
            const double r = ra > 0 ? ra : rb;
            meff = mass(r, ra > 0 ? A.rho : B.rho);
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
  auto mass = [&](int m) { return 4.0 / 3.0 * std::numbers::pi * rmin[m] * rmin[m] * rmin[m] * materials_[m].rho; };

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
    for (const Wall& w : walls_)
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

template <int D, class T>
void World<D, T>::refresh_kernel_view() {
  hot_.resize(p_.size());
  for (std::size_t i = 0; i < p_.size(); ++i)
    hot_[i] = {p_.x[0][i], p_.x[1][i], p_.v[0][i], p_.v[1][i], p_.w[0][i], p_.radius[i], p_.inv_mass[i], p_.type[i]};
}

template <int D, class T>
void World<D, T>::set_velocity(std::uint32_t id, const VecD<D>& v, const std::array<double, R>& w) {
  const std::size_t i = slot_of(id);
  for (int d = 0; d < D; ++d) {
    if (!std::isfinite(v[d])) refuse("velocity", v[d], "finite (m/s)");
    p_.v[d][i] = static_cast<T>(v[d]);
  }
  for (int r = 0; r < R; ++r) {
    if (!std::isfinite(w[r])) refuse("angular velocity", w[r], "finite (rad/s)");
    p_.w[r][i] = static_cast<T>(w[r]);
  }
  refresh_kernel_view();
  energy_ref_set_ = false;
  if (cfg_.energy_check_every > 0) check_energy();
}

template <int D, class T>
void World<D, T>::zero_velocities() {
  for (int d = 0; d < D; ++d) std::fill(p_.v[d].begin(), p_.v[d].end(), T(0));
  for (int r = 0; r < R; ++r) std::fill(p_.w[r].begin(), p_.w[r].end(), T(0));
  refresh_kernel_view();
  energy_ref_set_ = false;
  if (cfg_.energy_check_every > 0) check_energy();
}

template <int D, class T>
void World<D, T>::refresh_forces() {
  refresh_kernel_view();
  compute_forces(T(0), true);
  energy_ref_set_ = false;
  if (cfg_.energy_check_every > 0) check_energy();
}

template <int D, class T>
void World<D, T>::set_density(int material, double rho) {
  if (material < 0 || material >= nmat_)
    throw ParameterError("set_density: material " + std::to_string(material) + " does not exist");
  if (!(rho > 0) || !std::isfinite(rho)) refuse("rho", rho, "rho > 0 (kg/m^3)");
  materials_[material].rho = rho;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    if (p_.type[i] != material) continue;
    const double r = p_.radius[i];
    const double m = 4.0 / 3.0 * std::numbers::pi * r * r * r * rho;
    p_.mass[i] = static_cast<T>(m);
    p_.inv_mass[i] = static_cast<T>(1.0 / m);
    p_.inv_inertia[i] = static_cast<T>(1.0 / (0.4 * m * r * r));
  }
  build_coeffs();
  choose_time_step();
  refresh_kernel_view();
  compute_forces(T(0), false);
  energy_ref_set_ = false;
  if (cfg_.energy_check_every > 0) check_energy();
}

// ---------------------------------------------------------------------------------------------
// neighbours

template <int D, class T>
void World<D, T>::neighbour_build(bool reorder) {
  const std::size_t n = p_.size();
  const T skin = static_cast<T>(cfg_.skin);

  // grid over the particles' bounding box; cell side >= the largest small-small cutoff
  T lo[D], hi[D];
  for (int d = 0; d < D; ++d) {
    lo[d] = *std::min_element(p_.x[d].begin(), p_.x[d].end());
    hi[d] = *std::max_element(p_.x[d].begin(), p_.x[d].end());
  }
  T h = std::max(T(2) * r_small_max_ + skin, std::numeric_limits<T>::min());
  std::size_t nc[D];
  auto count_cells = [&] {
    std::size_t total = 1;
    for (int d = 0; d < D; ++d) {
      const double span = static_cast<double>(hi[d] - lo[d]) / h;
      nc[d] = static_cast<std::size_t>(std::min(span, 1e9)) + 1;
      total *= nc[d];
    }
    return total;
  };
  // a runaway particle must not blow up memory: coarsen the grid (correct, just slower)
  while (count_cells() > 4 * n + 1024) h *= 2;
  const std::size_t ncell = count_cells();
  auto cell_coord = [&](std::size_t i, int d) {
    return std::min(static_cast<std::size_t>((p_.x[d][i] - lo[d]) / h), nc[d] - 1);
  };
  auto cell_index = [&](std::size_t i) { return cell_coord(i, 0) + nc[0] * cell_coord(i, 1); };

  // reorder slots by cell (large particles last): counting sort keeps the order deterministic
  std::vector<std::uint32_t> perm(n);  // new slot -> old slot
  for (std::size_t i = 0; i < n; ++i) perm[i] = static_cast<std::uint32_t>(i);
  if (reorder) {
    cell_of_.resize(n);
    cell_start_.assign(ncell + 2, 0);
    for (std::size_t i = 0; i < n; ++i) {
      cell_of_[i] = static_cast<std::uint32_t>(large_[i] ? ncell : cell_index(i));
      ++cell_start_[cell_of_[i] + 1];
    }
    for (std::size_t c = 0; c < ncell + 1; ++c) cell_start_[c + 1] += cell_start_[c];
    for (std::size_t i = 0; i < n; ++i) perm[cell_start_[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
    p_.permute(perm);
    auto apply = [&](auto& vec) {
      auto tmp = vec;
      for (std::size_t i = 0; i < n; ++i) vec[i] = tmp[perm[i]];
    };
    apply(large_);
    apply(hot_);
    apply(acc_);
    const std::size_t nw = walls_.size();
    auto apply_wall = [&](std::vector<T>& vec) {
      if (vec.empty()) return;
      auto tmp = vec;
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t k = 0; k < nw; ++k) vec[i * nw + k] = tmp[perm[i] * nw + k];
    };
    apply_wall(wall_xi_);
    apply_wall(wall_psi_);
  }
  std::vector<std::uint32_t> old_slot_of_new = perm;

  // bin small particles
  cell_of_.resize(n);
  cell_start_.assign(ncell + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    cell_of_[i] = static_cast<std::uint32_t>(cell_index(i));
    if (!large_[i]) ++cell_start_[cell_of_[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_list_.resize(cell_start_[ncell]);
  {
    std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
      if (!large_[i]) cell_list_[fill[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
  }

  // new half list
  std::vector<std::uint32_t> start(n + 1, 0), nbj;
  nbj.reserve(nb_j_.size() + n);
  const auto& X = p_.x[0];
  const auto& Y = p_.x[1];
  const auto& Rad = p_.radius;
  auto within = [&](std::size_t i, std::size_t j) {
    const T dx = X[i] - X[j], dy = Y[i] - Y[j], rc = Rad[i] + Rad[j] + skin;
    return dx * dx + dy * dy < rc * rc;
  };
  for (std::size_t i = 0; i < n; ++i) {
    start[i] = static_cast<std::uint32_t>(nbj.size());
    const std::size_t cx = cell_coord(i, 0), cy = cell_coord(i, 1);
    if (!large_[i]) {
      // half stencil: own cell (j > i) and the forward cells E, NW, N, NE
      const std::size_t own = cx + nc[0] * cy;
      for (std::uint32_t q = cell_start_[own]; q < cell_start_[own + 1]; ++q) {
        const std::uint32_t j = cell_list_[q];
        if (j > i && within(i, j)) nbj.push_back(j);
      }
      const long offs[4][2] = {{1, 0}, {-1, 1}, {0, 1}, {1, 1}};
      for (const auto& o : offs) {
        const long ux = static_cast<long>(cx) + o[0], uy = static_cast<long>(cy) + o[1];
        if (ux < 0 || uy < 0 || ux >= static_cast<long>(nc[0]) || uy >= static_cast<long>(nc[1])) continue;
        const std::size_t c = static_cast<std::size_t>(ux) + nc[0] * static_cast<std::size_t>(uy);
        for (std::uint32_t q = cell_start_[c]; q < cell_start_[c + 1]; ++q) {
          const std::uint32_t j = cell_list_[q];
          if (within(i, j)) nbj.push_back(j);
        }
      }
    } else {
      // a large particle scans every cell its cutoff can reach, and other large ones (j > i)
      const long reach = static_cast<long>(std::ceil((Rad[i] + r_small_max_ + skin) / h));
      for (long uy = static_cast<long>(cy) - reach; uy <= static_cast<long>(cy) + reach; ++uy)
        for (long ux = static_cast<long>(cx) - reach; ux <= static_cast<long>(cx) + reach; ++ux) {
          if (ux < 0 || uy < 0 || ux >= static_cast<long>(nc[0]) || uy >= static_cast<long>(nc[1])) continue;
          const std::size_t c = static_cast<std::size_t>(ux) + nc[0] * static_cast<std::size_t>(uy);
          for (std::uint32_t q = cell_start_[c]; q < cell_start_[c + 1]; ++q) {
            const std::uint32_t j = cell_list_[q];
            if (within(i, j)) nbj.push_back(j);
          }
        }
      for (std::size_t j = i + 1; j < n; ++j)
        if (large_[j] && within(i, j)) nbj.push_back(static_cast<std::uint32_t>(j));
    }
  }
  start[n] = static_cast<std::uint32_t>(nbj.size());

  // carry the contact history from the old list (old slots) to the new one (new slots)
  std::vector<T> xi(nbj.size(), T(0)), psi(cfg_.rolling ? nbj.size() : 0, T(0));
  if (!nb_start_.empty()) {
    auto find_old = [&](std::uint32_t oa, std::uint32_t ob) -> std::int64_t {
      for (std::uint32_t k = nb_start_[oa]; k < nb_start_[oa + 1]; ++k)
        if (nb_j_[k] == ob) return k;
      return -1;
    };
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t k = start[i]; k < start[i + 1]; ++k) {
        const std::uint32_t oi = old_slot_of_new[i], oj = old_slot_of_new[nbj[k]];
        std::int64_t ko = find_old(oi, oj);
        if (ko < 0) {
          ko = find_old(oj, oi);
          // the pair is stored the other way round: history is antisymmetric in (i, j)
          if (ko >= 0) {
            xi[k] = hist_xi_[ko];
            if (cfg_.rolling) psi[k] = -hist_psi_[ko];
            continue;
          }
        }
        if (ko >= 0) {
          xi[k] = hist_xi_[ko];
          if (cfg_.rolling) psi[k] = hist_psi_[ko];
        }
      }
  }
  nb_start_.swap(start);
  nb_j_.swap(nbj);
  hist_xi_.swap(xi);
  hist_psi_.swap(psi);

  // near-wall list
  near_wall_.clear();
  const std::size_t nw = walls_.size();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = 0; k < nw; ++k) {
      const Wall& w = walls_[k];
      T s = 0;
      for (int d = 0; d < D; ++d) s += (p_.x[d][i] - static_cast<T>(w.point[d])) * static_cast<T>(w.normal[d]);
      if (s < Rad[i] + skin) {
        near_wall_.push_back(static_cast<std::uint32_t>(i * nw + k));
      } else {
        wall_xi_[i * nw + k] = 0;
        if (cfg_.rolling) wall_psi_[i * nw + k] = 0;
      }
    }

  for (int d = 0; d < D; ++d) p_.x_build[d] = p_.x[d];
  max_disp2_ = 0;
  ++builds_;
}

template <int D, class T>
void World<D, T>::rebuild_neighbours(bool reorder) {
  neighbour_build(reorder);
}

// ---------------------------------------------------------------------------------------------
// forces

template <int D, class T>
void World<D, T>::body_forces() {
  const std::size_t n = p_.size();
  const T c = static_cast<T>(cfg_.background_damping);
  const T gx = gravity_[0], gy = gravity_[1];
  const T* __restrict m = p_.mass.data();
  const KernelParticle<T>* __restrict h = hot_.data();
  ForceAcc<T>* __restrict a = acc_.data();
  if (c > 0)
    for (std::size_t i = 0; i < n; ++i) a[i] = {m[i] * (gx - c * h[i].vx), m[i] * (gy - c * h[i].vy), T(0), T(0)};
  else
    for (std::size_t i = 0; i < n; ++i) a[i] = {m[i] * gx, m[i] * gy, T(0), T(0)};
}

template <int D, class T>
template <class Normal, bool kRolling, bool kRecord>
void World<D, T>::pair_kernel(T dt_hist) {
  const std::size_t n = p_.size();
  const KernelParticle<T>* __restrict H = hot_.data();
  ForceAcc<T>* __restrict A = acc_.data();
  const std::uint32_t* __restrict nbj = nb_j_.data();
  const std::uint32_t* __restrict nbs = nb_start_.data();
  T* __restrict hxi = hist_xi_.data();
  T* __restrict hpsi = kRolling ? hist_psi_.data() : nullptr;
  const PairCoeffs<T>* coeffs = coeffs_.data();
  const T ovl_frac = static_cast<T>(cfg_.max_overlap_fraction);
  T worst = worst_overlap_;

  for (std::size_t i = 0; i < n; ++i) {
    const KernelParticle<T> pi = H[i];
    const T xi = pi.x, yi = pi.y, ri = pi.r, vxi = pi.vx, vyi = pi.vy, wi = pi.w, imi = pi.im;
    const PairCoeffs<T>* crow = coeffs + pi.type * nmat_;
    T fxi = 0, fyi = 0, tqi = 0;
    for (std::uint32_t k = nbs[i]; k < nbs[i + 1]; ++k) {
      const std::uint32_t j = nbj[k];
      const KernelParticle<T>& pj = H[j];
      const T dx = xi - pj.x, dy = yi - pj.y;
      const T rj = pj.r, rs = ri + rj;
      const T r2 = dx * dx + dy * dy;
      if (r2 >= rs * rs) {
        hxi[k] = 0;
        if constexpr (kRolling) hpsi[k] = 0;
        continue;
      }
      // geometry: n from j to i, t = perp(n)
      const T r = std::sqrt(r2);
      const T inv_r = T(1) / r;
      const T nx = dx * inv_r, ny = dy * inv_r;
      const T delta = rs - r;
      const T rmin = std::min(ri, rj);
      // overlap relative to the smaller radius, compared without a division
      if (delta > worst * rmin && delta > ovl_frac * rmin) {
        worst = delta / rmin;
        worst_i_ = static_cast<std::int64_t>(i);
        worst_j_ = j;
        worst_is_wall_ = false;
      }
      const T Reff = ri * rj / rs;
      const T meff = T(1) / (imi + pj.im);
      const T dvx = vxi - pj.vx, dvy = vyi - pj.vy;
      const T vn = dvx * nx + dvy * ny;
      const T vt = -dvx * ny + dvy * nx - (wi * ri + pj.w * rj);
      const T vr = kRolling ? Reff * (wi - pj.w) : T(0);
      T psi_dummy = 0;
      T& psi = kRolling ? hpsi[k] : psi_dummy;
      const ContactForce<T> cf =
          contact_force<T, Normal, kRolling>(crow[pj.type], Reff, meff, delta, vn, vt, vr, dt_hist, hxi[k], psi);
      const T Fx = cf.fn * nx - cf.ft * ny, Fy = cf.fn * ny + cf.ft * nx;
      fxi += Fx;
      fyi += Fy;
      tqi += -ri * cf.ft + (kRolling ? Reff * cf.fr : T(0));
      ForceAcc<T>& aj = A[j];
      aj.fx -= Fx;
      aj.fy -= Fy;
      aj.tq += -rj * cf.ft - (kRolling ? Reff * cf.fr : T(0));
      if constexpr (kRecord) records_.push_back({p_.id[i], p_.id[j], false, cf.fn, cf.ft, delta});
    }
    A[i].fx += fxi;
    A[i].fy += fyi;
    A[i].tq += tqi;
  }
  worst_overlap_ = worst;
}

template <int D, class T>
template <class Normal, bool kRolling, bool kRecord>
void World<D, T>::wall_kernel(T dt_hist) {
  const std::size_t nw = walls_.size();
  const T ovl_frac = static_cast<T>(cfg_.max_overlap_fraction);
  for (auto& wf : wall_force_) wf.fill(0.0);
  for (const std::uint32_t packed : near_wall_) {
    const std::size_t i = packed / nw, k = packed % nw;
    const Wall& w = walls_[k];
    const T nx = static_cast<T>(w.normal[0]), ny = static_cast<T>(w.normal[1]);
    const KernelParticle<T>& h = hot_[i];
    const T s = (h.x - static_cast<T>(w.point[0])) * nx + (h.y - static_cast<T>(w.point[1])) * ny;
    const T ri = h.r;
    const T delta = ri - s;
    if (delta <= 0) {
      wall_xi_[packed] = 0;
      if constexpr (kRolling) wall_psi_[packed] = 0;
      continue;
    }
    if (delta > worst_overlap_ * ri && delta > ovl_frac * ri) {
      worst_overlap_ = delta / ri;
      worst_i_ = static_cast<std::int64_t>(i);
      worst_j_ = static_cast<std::int64_t>(k);
      worst_is_wall_ = true;
    }
    const T vx = h.vx, vy = h.vy, wi = h.w;
    const T vn = vx * nx + vy * ny;
    const T vt = -vx * ny + vy * nx - wi * ri;
    const T vr = kRolling ? ri * wi : T(0);
    T psi_dummy = 0;
    T& psi = kRolling ? wall_psi_[packed] : psi_dummy;
    const ContactForce<T> cf = contact_force<T, Normal, kRolling>(
        coeffs_[p_.type[i] * nmat_ + w.material], ri, p_.mass[i], delta, vn, vt, vr, dt_hist, wall_xi_[packed], psi);
    const T Fx = cf.fn * nx - cf.ft * ny, Fy = cf.fn * ny + cf.ft * nx;
    acc_[i].fx += Fx;
    acc_[i].fy += Fy;
    acc_[i].tq += -ri * cf.ft + (kRolling ? ri * cf.fr : T(0));
    wall_force_[k][0] -= Fx;
    wall_force_[k][1] -= Fy;
    if constexpr (kRecord) records_.push_back({p_.id[i], static_cast<std::uint32_t>(k), true, cf.fn, cf.ft, delta});
  }
}

template <int D, class T>
void World<D, T>::contacts_and_walls(T dt_hist, bool record) {
  auto run = [&](auto normal_tag, auto rolling_tag) {
    using Normal = decltype(normal_tag);
    constexpr bool kRolling = decltype(rolling_tag)::value;
    {
      StageTimer t{times_.seconds[3]};
      if (record)
        pair_kernel<Normal, kRolling, true>(dt_hist);
      else
        pair_kernel<Normal, kRolling, false>(dt_hist);
    }
    {
      StageTimer t{times_.seconds[4]};
      if (record)
        wall_kernel<Normal, kRolling, true>(dt_hist);
      else
        wall_kernel<Normal, kRolling, false>(dt_hist);
    }
  };
  if (record) records_.clear();
  const bool hertz = cfg_.normal == NormalLaw::hertz;
  if (hertz && cfg_.rolling)
    run(HertzNormal<T>{}, std::true_type{});
  else if (hertz)
    run(HertzNormal<T>{}, std::false_type{});
  else if (cfg_.rolling)
    run(LinearNormal<T>{}, std::true_type{});
  else
    run(LinearNormal<T>{}, std::false_type{});
}

template <int D, class T>
void World<D, T>::compute_forces(T dt_hist, bool record) {
  {
    StageTimer t{times_.seconds[2]};
    body_forces();
  }
  contacts_and_walls(dt_hist, record);
  check_overlap_failure();
}

// ---------------------------------------------------------------------------------------------
// step

template <int D, class T>
void World<D, T>::step(bool record) {
  const std::size_t n = p_.size();
  ++step_;  // the step being computed; failures name it
  time_ += dt_;
  const T dt = static_cast<T>(dt_), half = T(0.5) * dt;
  {
    // integrate: half kick and drift; track the largest displacement since the last build
    StageTimer t{times_.seconds[0]};
    T* __restrict X = p_.x[0].data();
    T* __restrict Y = p_.x[1].data();
    T* __restrict VX = p_.v[0].data();
    T* __restrict VY = p_.v[1].data();
    T* __restrict W = p_.w[0].data();
    const ForceAcc<T>* __restrict A = acc_.data();
    const T* __restrict IM = p_.inv_mass.data();
    const T* __restrict II = p_.inv_inertia.data();
    const T* __restrict XB = p_.x_build[0].data();
    const T* __restrict YB = p_.x_build[1].data();
    KernelParticle<T>* __restrict H = hot_.data();
    T md2 = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const T ax = half * A[i].fx * IM[i], ay = half * A[i].fy * IM[i], aw = half * A[i].tq * II[i];
      VX[i] += ax;
      VY[i] += ay;
      W[i] += aw;
      X[i] += dt * VX[i];
      Y[i] += dt * VY[i];
      // the kernels' view: new position, predicted velocity v(t + dt) = v(t + dt/2) + dt/2 a(t)
      H[i].x = X[i];
      H[i].y = Y[i];
      H[i].vx = VX[i] + ax;
      H[i].vy = VY[i] + ay;
      H[i].w = W[i] + aw;
      const T ex = X[i] - XB[i], ey = Y[i] - YB[i];
      md2 = std::max(md2, ex * ex + ey * ey);
    }
    max_disp2_ = md2;
  }
  {
    StageTimer t{times_.seconds[1]};
    const T skin = static_cast<T>(cfg_.skin);
    if (T(4) * max_disp2_ > skin * skin) {
      const bool reorder = cfg_.reorder_every > 0 && builds_ % cfg_.reorder_every == 0;
      neighbour_build(reorder);
    }
  }
  compute_forces(dt, record);
  {
    // integrate: second half kick; catch non-finite values here, before they spread
    StageTimer t{times_.seconds[5]};
    T* __restrict VX = p_.v[0].data();
    T* __restrict VY = p_.v[1].data();
    T* __restrict W = p_.w[0].data();
    const ForceAcc<T>* __restrict A = acc_.data();
    const T* __restrict IM = p_.inv_mass.data();
    const T* __restrict II = p_.inv_inertia.data();
    T acc = 0;
    for (std::size_t i = 0; i < n; ++i) {
      VX[i] += half * A[i].fx * IM[i];
      VY[i] += half * A[i].fy * IM[i];
      W[i] += half * A[i].tq * II[i];
      acc += VX[i] * T(0) + VY[i] * T(0) + W[i] * T(0);  // NaN/inf propagate into acc
    }
    if (!std::isfinite(acc)) {
      // name the origin: a non-finite position came from this step's drift, so look there first
      std::size_t bad = n;
      for (std::size_t i = 0; i < n && bad == n; ++i)
        if (!std::isfinite(p_.x[0][i]) || !std::isfinite(p_.x[1][i])) bad = i;
      for (std::size_t i = 0; i < n && bad == n; ++i)
        if (!std::isfinite(VX[i]) || !std::isfinite(VY[i]) || !std::isfinite(W[i])) bad = i;
      const std::size_t i = bad < n ? bad : 0;
      fail("non-finite", i,
           "non-finite velocity or position of particle " + std::to_string(p_.id[i]) +
               "; likely cause: time step too large for this stiffness (dt = " + fmt_g(dt_) + " s, stability limit " +
               fmt_g(limits_.dt_limit) + " s)");
    }
  }
  {
    StageTimer t{times_.seconds[6]};
    if (cfg_.energy_check_every > 0 && step_ % cfg_.energy_check_every == 0) check_energy();
  }
}

// ---------------------------------------------------------------------------------------------
// checks and diagnostics

template <int D, class T>
void World<D, T>::fail(const std::string& kind, std::size_t slot, const std::string& msg) const {
  const std::int64_t id = slot < p_.size() ? static_cast<std::int64_t>(p_.id[slot]) : -1;
  throw NumericalFailure("step " + std::to_string(step_) + " (t = " + fmt_g(time_) + " s): " + msg, step_, id, kind);
}

template <int D, class T>
void World<D, T>::check_overlap_failure() {
  if (worst_i_ < 0) return;
  const std::size_t i = static_cast<std::size_t>(worst_i_);
  const std::string other =
      worst_is_wall_ ? "wall '" + walls_[worst_j_].name + "'" : "particle " + std::to_string(p_.id[worst_j_]);
  fail("overlap", i,
       "particle " + std::to_string(p_.id[i]) + " overlaps " + other + " by " + fmt_g(worst_overlap_) +
           " of the smaller radius (limit max_overlap_fraction = " + fmt_g(cfg_.max_overlap_fraction) +
           "); likely cause: time step too large for this stiffness or impact speed (dt = " + fmt_g(dt_) +
           " s, stability limit " + fmt_g(limits_.dt_limit) + " s), or particles created overlapping");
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
    fail("energy-growth", worst,
         "total energy grew from " + fmt_g(energy_ref_) + " J to " + fmt_g(e) + " J (tolerance " +
             fmt_g(cfg_.energy_growth_tolerance) + " relative) in a system that cannot gain energy; fastest particle " +
             std::to_string(p_.id[worst]) + "; likely cause: time step too large for this stiffness (dt = " +
             fmt_g(dt_) + " s, stability limit " + fmt_g(limits_.dt_limit) + " s)");
  }
}

template <int D, class T>
void World<D, T>::reset_energy_reference() {
  energy_ref_set_ = false;
}

template <int D, class T>
EnergyReport World<D, T>::energy() const {
  EnergyReport rep;
  const std::size_t n = p_.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double m = p_.mass[i];
    double v2 = 0, pe = 0;
    for (int d = 0; d < D; ++d) {
      v2 += double(p_.v[d][i]) * p_.v[d][i];
      pe -= m * cfg_.gravity[d] * (d == 1 ? double(p_.x[d][i]) - pe_ref_height_ : double(p_.x[d][i]));
    }
    rep.kinetic += 0.5 * m * v2;
    rep.rotational += 0.5 * double(p_.w[0][i]) * p_.w[0][i] / p_.inv_inertia[i];
    rep.gravitational += pe;
  }
  auto add_elastic = [&](const PairCoeffs<T>& c, T Reff, T delta, T xi) {
    T fe, S;
    if (cfg_.normal == NormalLaw::hertz) {
      HertzNormal<T>::eval(c, Reff, delta, fe, S);
      rep.elastic += HertzNormal<T>::energy(c, Reff, delta);
    } else {
      LinearNormal<T>::eval(c, Reff, delta, fe, S);
      rep.elastic += LinearNormal<T>::energy(c, Reff, delta);
    }
    rep.tangential += 0.5 * double(c.kt_factor * S) * xi * xi;
  };
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t k = nb_start_[i]; k < nb_start_[i + 1]; ++k) {
      const std::uint32_t j = nb_j_[k];
      const T dx = p_.x[0][i] - p_.x[0][j], dy = p_.x[1][i] - p_.x[1][j], rs = p_.radius[i] + p_.radius[j];
      const T r2 = dx * dx + dy * dy;
      if (r2 >= rs * rs) continue;
      const T delta = rs - std::sqrt(r2);
      add_elastic(coeffs_[p_.type[i] * nmat_ + p_.type[j]], p_.radius[i] * p_.radius[j] / rs, delta, hist_xi_[k]);
    }
  const std::size_t nw = walls_.size();
  for (const std::uint32_t packed : near_wall_) {
    const std::size_t i = packed / nw, k = packed % nw;
    const Wall& w = walls_[k];
    double s = 0;
    for (int d = 0; d < D; ++d) s += (double(p_.x[d][i]) - w.point[d]) * w.normal[d];
    const double delta = p_.radius[i] - s;
    if (delta <= 0) continue;
    add_elastic(coeffs_[p_.type[i] * nmat_ + w.material], p_.radius[i], static_cast<T>(delta), wall_xi_[packed]);
  }
  return rep;
}

template <int D, class T>
std::size_t World<D, T>::contact_count() const {
  std::size_t c = 0;
  for (std::size_t i = 0; i < p_.size(); ++i)
    for (std::uint32_t k = nb_start_[i]; k < nb_start_[i + 1]; ++k) {
      const std::uint32_t j = nb_j_[k];
      const T dx = p_.x[0][i] - p_.x[0][j], dy = p_.x[1][i] - p_.x[1][j], rs = p_.radius[i] + p_.radius[j];
      if (dx * dx + dy * dy < rs * rs) ++c;
    }
  const std::size_t nw = walls_.size();
  for (const std::uint32_t packed : near_wall_) {
    const std::size_t i = packed / nw, k = packed % nw;
    double s = 0;
    for (int d = 0; d < D; ++d) s += (double(p_.x[d][i]) - walls_[k].point[d]) * walls_[k].normal[d];
    if (p_.radius[i] - s > 0) ++c;
  }
  return c;
}

template <int D, class T>
std::size_t World<D, T>::slot_of(std::uint32_t id) const {
  for (std::size_t i = 0; i < p_.size(); ++i)
    if (p_.id[i] == id) return i;
  throw ParameterError("no particle with id " + std::to_string(id));
}

template <int D, class T>
T World<D, T>::pair_history(std::uint32_t id_a, std::uint32_t id_b) const {
  const std::size_t a = slot_of(id_a), b = slot_of(id_b);
  for (std::uint32_t k = nb_start_[a]; k < nb_start_[a + 1]; ++k)
    if (nb_j_[k] == b) return hist_xi_[k];
  for (std::uint32_t k = nb_start_[b]; k < nb_start_[b + 1]; ++k)
    if (nb_j_[k] == a) return hist_xi_[k];
  return T(0);
}

template <int D, class T>
std::vector<typename World<D, T>::PairHistory> World<D, T>::pair_histories() const {
  std::vector<PairHistory> out;
  for (std::size_t i = 0; i < p_.size(); ++i)
    for (std::uint32_t k = nb_start_[i]; k < nb_start_[i + 1]; ++k) {
      const T xi = hist_xi_[k], psi = cfg_.rolling ? hist_psi_[k] : T(0);
      if (xi == 0 && psi == 0) continue;
      const std::uint32_t a = p_.id[i], b = p_.id[nb_j_[k]];
      out.push_back(a < b ? PairHistory{a, b, xi, psi} : PairHistory{b, a, xi, -psi});
    }
  std::sort(out.begin(), out.end(), [](const PairHistory& x, const PairHistory& y) {
    return std::tie(x.id_a, x.id_b) < std::tie(y.id_a, y.id_b);
  });
  return out;
}

template <int D, class T>
typename World<D, T>::State World<D, T>::save_state() const {
  State s;
  s.step = step_;
  s.time = time_;
  s.id = p_.id;
  s.x = p_.x;
  s.v = p_.v;
  s.x_build = p_.x_build;
  s.w = p_.w;
  s.acc = acc_;
  s.nb_start = nb_start_;
  s.nb_j = nb_j_;
  s.near_wall = near_wall_;
  s.hist_xi = hist_xi_;
  s.hist_psi = hist_psi_;
  s.wall_xi = wall_xi_;
  s.wall_psi = wall_psi_;
  s.builds = builds_;
  s.energy_ref = energy_ref_;
  s.pe_ref_height = pe_ref_height_;
  s.energy_ref_set = energy_ref_set_;
  return s;
}

template <int D, class T>
void World<D, T>::load_state(const State& s) {
  const std::size_t n = p_.size();
  if (s.id.size() != n || s.nb_start.size() != n + 1 || s.wall_xi.size() != wall_xi_.size() ||
      s.hist_xi.size() + 0 != (s.nb_start.empty() ? 0 : s.nb_start.back()) || s.acc.size() != n)
    throw ParameterError("saved state does not fit this scene (particle or wall count differs)");
  // the permutation from this world's slots to the saved ones, by id
  std::vector<std::uint32_t> slot_of_id(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (p_.id[i] >= n) throw ParameterError("saved state: particle ids do not match");
    slot_of_id[p_.id[i]] = static_cast<std::uint32_t>(i);
  }
  std::vector<std::uint32_t> perm(n);  // new slot -> current slot
  for (std::size_t i = 0; i < n; ++i) {
    if (s.id[i] >= n) throw ParameterError("saved state: particle ids do not match");
    perm[i] = slot_of_id[s.id[i]];
  }
  p_.permute(perm);
  {
    auto tmp = large_;
    for (std::size_t i = 0; i < n; ++i) large_[i] = tmp[perm[i]];
  }
  step_ = s.step;
  time_ = s.time;
  p_.x = s.x;
  p_.v = s.v;
  p_.x_build = s.x_build;
  p_.w = s.w;
  acc_ = s.acc;
  nb_start_ = s.nb_start;
  nb_j_ = s.nb_j;
  near_wall_ = s.near_wall;
  hist_xi_ = s.hist_xi;
  hist_psi_ = s.hist_psi;
  wall_xi_ = s.wall_xi;
  wall_psi_ = s.wall_psi;
  builds_ = s.builds;
  energy_ref_ = s.energy_ref;
  pe_ref_height_ = s.pe_ref_height;
  energy_ref_set_ = s.energy_ref_set;
  refresh_kernel_view();
}

template <int D, class T>
void World<D, T>::set_pair_histories(const std::vector<PairHistory>& h) {
  std::vector<std::uint32_t> slot(p_.size());
  for (std::size_t i = 0; i < p_.size(); ++i) slot[p_.id[i]] = static_cast<std::uint32_t>(i);
  for (const PairHistory& e : h) {
    if (e.id_a >= p_.size() || e.id_b >= p_.size()) throw ParameterError("pair history names an unknown particle");
    const std::uint32_t a = slot[e.id_a], b = slot[e.id_b];
    for (std::uint32_t k = nb_start_[a]; k < nb_start_[a + 1]; ++k)
      if (nb_j_[k] == b) {
        hist_xi_[k] = e.xi;
        if (cfg_.rolling) hist_psi_[k] = e.psi;  // stored oriented from id_a to id_b
      }
    for (std::uint32_t k = nb_start_[b]; k < nb_start_[b + 1]; ++k)
      if (nb_j_[k] == a) {
        hist_xi_[k] = e.xi;
        if (cfg_.rolling) hist_psi_[k] = -e.psi;
      }
  }
}

template <int D, class T>
std::vector<typename World<D, T>::WallHistory> World<D, T>::wall_histories() const {
  std::vector<WallHistory> out;
  const std::size_t nw = walls_.size();
  for (std::size_t i = 0; i < p_.size(); ++i)
    for (std::size_t k = 0; k < nw; ++k) {
      const T xi = wall_xi_[i * nw + k], psi = cfg_.rolling ? wall_psi_[i * nw + k] : T(0);
      if (xi != 0 || psi != 0) out.push_back({p_.id[i], static_cast<std::uint32_t>(k), xi, psi});
    }
  std::sort(out.begin(), out.end(),
            [](const WallHistory& a, const WallHistory& b) { return std::tie(a.id, a.wall) < std::tie(b.id, b.wall); });
  return out;
}

template <int D, class T>
void World<D, T>::set_wall_histories(const std::vector<WallHistory>& h) {
  const std::size_t nw = walls_.size();
  std::vector<std::uint32_t> slot(p_.size());
  for (std::size_t i = 0; i < p_.size(); ++i) slot[p_.id[i]] = static_cast<std::uint32_t>(i);
  for (const WallHistory& e : h) {
    if (e.id >= p_.size() || e.wall >= nw) throw ParameterError("wall history names an unknown particle or wall");
    wall_xi_[slot[e.id] * nw + e.wall] = e.xi;
    if (cfg_.rolling) wall_psi_[slot[e.id] * nw + e.wall] = e.psi;
  }
}

template <int D, class T>
typename World<D, T>::ParticleContacts World<D, T>::contacts_of(std::uint32_t id) const {
  const std::size_t a = slot_of(id);
  ParticleContacts out;
  const double m = p_.mass[a];
  out.fx = double(acc_[a].fx) - m * (cfg_.gravity[0] - cfg_.background_damping * double(hot_[a].vx));
  out.fy = double(acc_[a].fy) - m * (cfg_.gravity[1] - cfg_.background_damping * double(hot_[a].vy));
  auto touching = [&](std::size_t i, std::size_t j) {
    const T dx = p_.x[0][i] - p_.x[0][j], dy = p_.x[1][i] - p_.x[1][j], rs = p_.radius[i] + p_.radius[j];
    return dx * dx + dy * dy < rs * rs;
  };
  for (std::uint32_t k = nb_start_[a]; k < nb_start_[a + 1]; ++k) out.count += touching(a, nb_j_[k]);
  for (std::size_t i = 0; i < p_.size(); ++i)
    if (i != a)
      for (std::uint32_t k = nb_start_[i]; k < nb_start_[i + 1]; ++k)
        if (nb_j_[k] == a) out.count += touching(i, a);
  const std::size_t nw = walls_.size();
  for (const std::uint32_t packed : near_wall_) {
    if (packed / nw != a) continue;
    const Wall& w = walls_[packed % nw];
    double s = 0;
    for (int d = 0; d < D; ++d) s += (double(p_.x[d][a]) - w.point[d]) * w.normal[d];
    out.count += p_.radius[a] - s > 0;
  }
  return out;
}

template class World<2, double>;
template class World<2, float>;

}  // namespace qs
