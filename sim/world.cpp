#include "sim/world.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>

#include "sim/integrator.h"

namespace qs {

namespace {

using Clock = std::chrono::steady_clock;

void refuse(const std::string& key, double value, const std::string& allowed) { refuse_range(key, value, allowed); }

// Scoped stage timer: adds the elapsed wall time to one stage slot.
struct StageTimer {
  double& slot;
  Clock::time_point t0 = Clock::now();
  ~StageTimer() { slot += std::chrono::duration<double>(Clock::now() - t0).count(); }
};

}  // namespace

int hardware_threads() { return std::max(1, static_cast<int>(std::thread::hardware_concurrency())); }

namespace {
std::atomic<int> g_forced_threads{0};
}
void force_threads_for_tests(int n) { g_forced_threads.store(std::max(0, n)); }

// ---------------------------------------------------------------------------------------------
// set-up (the checks and coefficients are in world_setup.cpp)

template <int D, class T>
World<D, T>::World(const WorldSpec<D>& spec) {
  validate_and_build(spec);
  if (const int forced = g_forced_threads.load(); forced > 0) cfg_.threads = forced, cfg_.parallel_grain = 1;
  build_coeffs();
  choose_time_step();
  forces_.assign(p_.size(), ForceAcc<T>{});
  if (cfg_.sleep.enabled) {
    asleep_.assign(p_.size(), 0);
    quiet_.assign(p_.size(), 0);
  }
  refresh_kernel_view();
  neighbour_build(cfg_.reorder_every > 0);
  compute_forces(T(0), false);                      // forces at t = 0 for the first half kick; history untouched
  if (cfg_.energy_check_every > 0) check_energy();  // sets the reference energy
}

template <int D, class T>
void World<D, T>::set_threads(int n) {
  if (n < 1) refuse("threads", n, ">= 1");
  cfg_.threads = n;
}

template <int D, class T>
int World<D, T>::active_threads() const {
  const std::size_t by_size = p_.size() / static_cast<std::size_t>(cfg_.parallel_grain);
  return static_cast<int>(std::clamp<std::size_t>(by_size, 1, static_cast<std::size_t>(cfg_.threads)));
}

template <int D, class T>
void World<D, T>::refresh_kernel_view() {
  fill_kernel_view(p_, hot_);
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
    const double m = sphere_mass(r, rho);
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
// the step: the stages of stage.h, in order, each timed

template <int D, class T>
void World<D, T>::step(bool record) {
  ++step_;  // the step being computed; failures name it
  time_ += dt_;
  dt_hist_ = static_cast<T>(dt_);
  record_ = record;
  for (const Stage s : kStageOrder) {
    StageTimer t{times_[s]};
    (this->*kStageFns[static_cast<int>(s)])();
  }
}

template <int D, class T>
void World<D, T>::stage_integrate() {
  const T dt = static_cast<T>(dt_);
  if (cfg_.sleep.enabled) {
    max_disp2_ = frictionless_
                     ? kick_drift<T, true, false>(p_, forces_.data(), hot_.data(), dt, active_threads(), asleep_.data())
                     : kick_drift<T, true>(p_, forces_.data(), hot_.data(), dt, active_threads(), asleep_.data());
    awake_steps_ += static_cast<double>(p_.size() - asleep_count());
  } else {
    max_disp2_ = frictionless_ ? kick_drift<T, false, false>(p_, forces_.data(), hot_.data(), dt, active_threads())
                               : kick_drift(p_, forces_.data(), hot_.data(), dt, active_threads());
  }
}

template <int D, class T>
std::size_t World<D, T>::asleep_count() const {
  std::size_t c = 0;
  for (const std::uint8_t a : asleep_) c += a;
  return c;
}

template <int D, class T>
void World<D, T>::update_sleep() {
  const SleepConfig& c = cfg_.sleep;
  const std::size_t n = p_.size();
  const T vs = static_cast<T>(c.speed), vs2 = vs * vs;
  const T reach2 = static_cast<T>(c.awake_distance * c.awake_distance);
  // the largest speed change the net force may make over the quiet window
  const T window = static_cast<T>(dt_ * c.check_every * c.quiet_checks);
  std::vector<std::size_t> anchors;
  for (std::size_t i = 0; i < n; ++i)
    if (p_.type[i] == c.anchor_material) anchors.push_back(i);
  auto near_anchor = [&](std::size_t i) {
    for (const std::size_t a : anchors) {
      const T dx = p_.x[0][i] - p_.x[0][a], dy = p_.x[1][i] - p_.x[1][a];
      if (dx * dx + dy * dy < reach2) return true;
    }
    return false;
  };
  auto wake = [&](std::size_t i) {
    asleep_[i] = 0;
    quiet_[i] = 0;
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (p_.type[i] == c.anchor_material || near_anchor(i)) {
      wake(i);
      continue;
    }
    if (asleep_[i]) continue;
    const T vx = p_.v[0][i], vy = p_.v[1][i], wr = p_.w[0][i] * p_.radius[i];
    const T fx = forces_[i].fx, fy = forces_[i].fy;
    const T dv = window * std::sqrt(fx * fx + fy * fy) * p_.inv_mass[i];
    if (vx * vx + vy * vy < vs2 && wr * wr < vs2 && dv < vs) {
      if (++quiet_[i] >= c.quiet_checks) {
        asleep_[i] = 1;
        p_.v[0][i] = p_.v[1][i] = p_.w[0][i] = T(0);
        hot_[i].vx = hot_[i].vy = hot_[i].w = T(0);
      }
    } else {
      quiet_[i] = 0;
    }
  }
  // a touching awake partner that moves wakes a sleeper (in list order; no cascade in one check)
  const auto& start = contacts_.start();
  const auto& partner = contacts_.partner();
  std::vector<std::uint8_t> woken(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t k = start[i]; k < start[i + 1]; ++k) {
      const std::size_t j = partner[k];
      if (asleep_[i] == asleep_[j]) continue;
      const std::size_t a = asleep_[i] ? j : i, z = asleep_[i] ? i : j;  // awake, asleep
      const T dx = p_.x[0][i] - p_.x[0][j], dy = p_.x[1][i] - p_.x[1][j], rs = p_.radius[i] + p_.radius[j];
      if (dx * dx + dy * dy >= rs * rs) continue;
      const T vx = p_.v[0][a], vy = p_.v[1][a], wr = p_.w[0][a] * p_.radius[a];
      if (vx * vx + vy * vy >= vs2 || wr * wr >= vs2) woken[z] = 1;
    }
  for (std::size_t i = 0; i < n; ++i)
    if (woken[i]) wake(i);
}

template <int D, class T>
void World<D, T>::stage_neighbours() {
  if (cfg_.sleep.enabled && step_ % cfg_.sleep.check_every == 0) update_sleep();
  const T skin = static_cast<T>(cfg_.skin);
  if (T(4) * max_disp2_ > skin * skin) {
    const bool reorder = cfg_.reorder_every > 0 && contacts_.builds() % cfg_.reorder_every == 0;
    neighbour_build(reorder);
  }
}

template <int D, class T>
ForceInput<T> World<D, T>::force_input() const {
  return {hot_.data(),
          const_cast<ForceAcc<T>*>(forces_.data()),
          p_.size(),
          coeffs_.data(),
          nmat_,
          cfg_.normal,
          cfg_.rolling,
          dt_hist_,
          static_cast<T>(cfg_.max_overlap_fraction),
          active_threads(),
          record_,
          cfg_.sleep.enabled ? asleep_.data() : nullptr,
          frictionless_};
}

template <int D, class T>
void World<D, T>::stage_forces() {
  qs::body_forces(force_input(), p_.mass.data(), gravity_, static_cast<T>(cfg_.background_damping));
}

template <int D, class T>
void World<D, T>::stage_contacts() {
  over_ |= qs::pair_forces(force_input(), contacts_, scratch_);
}

template <int D, class T>
void World<D, T>::stage_walls() {
  over_ |= qs::wall_forces(force_input(), contacts_, walls_, p_.mass.data(), wall_force_, scratch_);
  if (record_) collect_records();
  check_overlap_failure();
}

template <int D, class T>
void World<D, T>::stage_integrate2() {
  const T dt = static_cast<T>(dt_);
  const std::uint8_t* z = asleep_.data();
  const bool finite = cfg_.sleep.enabled
                          ? (frictionless_ ? kick<T, true, false>(p_, forces_.data(), dt, active_threads(), z)
                                           : kick<T, true>(p_, forces_.data(), dt, active_threads(), z))
                          : (frictionless_ ? kick<T, false, false>(p_, forces_.data(), dt, active_threads())
                                           : kick(p_, forces_.data(), dt, active_threads()));
  if (!finite) check_finite();
}

template <int D, class T>
void World<D, T>::stage_record() {
  if (cfg_.energy_check_every > 0 && step_ % cfg_.energy_check_every == 0) check_energy();
}

template <int D, class T>
void World<D, T>::compute_forces(T dt_hist, bool record) {
  dt_hist_ = dt_hist;
  record_ = record;
  {
    StageTimer t{times_[Stage::forces]};
    stage_forces();
  }
  {
    StageTimer t{times_[Stage::contacts]};
    stage_contacts();
  }
  {
    StageTimer t{times_[Stage::walls]};
    stage_walls();
  }
}

template <int D, class T>
void World<D, T>::collect_records() {
  records_.clear();
  contacts_.for_each_touching(p_, walls_, [&](const Touch<T>& c) {
    if (c.wall)
      records_.push_back(
          {p_.id[c.i], static_cast<std::uint32_t>(c.j), true, scratch_.wall_fn[c.k], scratch_.wall_ft[c.k], c.delta});
    else
      records_.push_back({p_.id[c.i], p_.id[c.j], false, scratch_.fn[c.k], scratch_.ft[c.k], c.delta});
  });
}

// ---------------------------------------------------------------------------------------------
// neighbours: the search finds the pairs (neighbours.cpp), the contact list keeps their history

template <int D, class T>
void World<D, T>::permute_slots(const std::vector<std::uint32_t>& old_of_new) {
  p_.permute(old_of_new);
  search_.permute(old_of_new);
  auto apply = [&](auto& vec) {
    auto tmp = vec;
    for (std::size_t i = 0; i < old_of_new.size(); ++i) vec[i] = tmp[old_of_new[i]];
  };
  apply(hot_);
  apply(forces_);
  if (cfg_.sleep.enabled) {
    apply(asleep_);
    apply(quiet_);
  }
  contacts_.permute_walls(old_of_new);
}

template <int D, class T>
void World<D, T>::neighbour_build(bool reorder) {
  const std::size_t n = p_.size();
  const T skin = static_cast<T>(cfg_.skin);
  search_.lay_grid(p_, skin);
  std::vector<std::uint32_t> old_of_new(n);
  for (std::size_t i = 0; i < n; ++i) old_of_new[i] = static_cast<std::uint32_t>(i);
  if (reorder) {
    old_of_new = search_.cell_order(p_);
    permute_slots(old_of_new);
  }
  std::vector<std::uint32_t> start, partner;
  search_.half_list(p_, skin, start, partner, contacts_.num_pairs());
  contacts_.replace_pairs(std::move(start), std::move(partner), old_of_new);
  contacts_.rebuild_walls(n, [&](std::size_t i, std::size_t k) {
    return walls_[k].distance(p_.x[0][i], p_.x[1][i]) < p_.radius[i] + skin;
  });
  for (int d = 0; d < D; ++d) p_.x_build[d] = p_.x[d];
  max_disp2_ = 0;
}

// ---------------------------------------------------------------------------------------------
// state

template <int D, class T>
std::size_t World<D, T>::slot_of(std::uint32_t id) const {
  for (std::size_t i = 0; i < p_.size(); ++i)
    if (p_.id[i] == id) return i;
  throw ParameterError("no particle with id " + std::to_string(id));
}

template <int D, class T>
typename World<D, T>::Constants World<D, T>::constants_by_id() const {
  const std::size_t n = p_.size();
  Constants c{std::vector<std::uint8_t>(n), std::vector<T>(n), std::vector<T>(n), std::vector<T>(n), std::vector<T>(n)};
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t id = p_.id[i];
    c.type[id] = p_.type[i];
    c.radius[id] = p_.radius[i];
    c.mass[id] = p_.mass[i];
    c.inv_mass[id] = p_.inv_mass[i];
    c.inv_inertia[id] = p_.inv_inertia[i];
  }
  return c;
}

template <int D, class T>
void World<D, T>::after_load(const Constants& by_id) {
  const std::size_t n = by_id.type.size();
  auto bad = [](const std::string& what) { throw ParameterError("saved state does not fit this scene: " + what); };
  if (p_.id.size() != n) bad("particle count differs");
  std::vector<std::uint8_t> seen(n, 0);
  for (const std::uint32_t id : p_.id) {
    if (id >= n || seen[id]) bad("particle ids are not a permutation of 0..N-1");
    seen[id] = 1;
  }
  for (int d = 0; d < D; ++d)
    if (p_.x[d].size() != n || p_.v[d].size() != n || p_.x_build[d].size() != n) bad("a position field's length");
  for (int r = 0; r < R; ++r)
    if (p_.w[r].size() != n) bad("an angular velocity field's length");
  if (forces_.size() != n) bad("the force field's length");
  if (cfg_.sleep.enabled && (asleep_.size() != n || quiet_.size() != n)) bad("the frozen far field's length");
  contacts_.after_load(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t id = p_.id[i];
    p_.type[i] = by_id.type[id];
    p_.radius[i] = by_id.radius[id];
    p_.mass[i] = by_id.mass[id];
    p_.inv_mass[i] = by_id.inv_mass[id];
    p_.inv_inertia[i] = by_id.inv_inertia[id];
  }
  search_.classify(p_.radius, cfg_.large_radius_factor);
  refresh_kernel_view();
}

template <int D, class T>
std::size_t World<D, T>::memory_bytes() const {
  std::size_t b = 0;
  auto add = [&](const auto& v) { b += v.capacity() * sizeof(v[0]); };
  add(p_.id);
  add(p_.type);
  for (const auto* f : {&p_.radius, &p_.mass, &p_.inv_mass, &p_.inv_inertia}) add(*f);
  for (int d = 0; d < D; ++d) {
    add(p_.x[d]);
    add(p_.v[d]);
    add(p_.x_build[d]);
  }
  for (int r = 0; r < R; ++r) add(p_.w[r]);
  add(hot_);
  add(forces_);
  b += contacts_.memory_bytes();
  add(scratch_.partner);
  add(scratch_.row);
  add(scratch_.fn);
  add(scratch_.ft);
  add(scratch_.wall_fn);
  add(scratch_.wall_ft);
  b += search_.memory_bytes();
  return b;
}

template class World<2, double>;
template class World<2, float>;

}  // namespace qs
