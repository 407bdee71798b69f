#include "app/experiment.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "app/binio.h"
#include "app/world_state.h"

namespace qs {

namespace {

constexpr const char* kCheckpointMagic = "quicksand-checkpoint-v1";

std::vector<ParticleSpec<2>> with_intruder(const Scene& s, const PreparedBed& bed, double& y0) {
  std::vector<ParticleSpec<2>> p = bed.particles;
  const double R = 0.5 * s.intruder_d(), xc = s.release_x();
  y0 = intruder_release_height(p, xc, R);
  ParticleSpec<2> q;
  q.x = {xc, y0};
  q.radius = R;
  q.material = 1;
  p.push_back(q);
  return p;
}

// The run's World: the scene's numerics (run_scene) and, with numerics.frozen_far_field, the
// sleeping of particles far from the intruder (material 1).
WorldSpec<2> run_world_spec(const Scene& s, std::vector<ParticleSpec<2>> particles) {
  WorldSpec<2> w = scene_world_spec(run_scene(s), std::move(particles), s.bed_density(), 0.0);
  if (s.numerics_frozen_far_field) {
    w.config.sleep.enabled = true;
    w.config.sleep.anchor_material = 1;
    w.config.sleep.awake_distance = s.numerics_freeze_distance * s.intruder_d();
    w.config.sleep.speed = s.numerics_freeze_speed;
  }
  return w;
}

World<2, double> make_world(const Scene& s, const PreparedBed& bed) {
  double y0 = 0;
  World<2, double> w(run_world_spec(s, with_intruder(s, bed, y0)));
  w.set_pair_histories(bed.pairs);
  w.set_wall_histories(bed.walls);
  w.refresh_forces();  // the release state's forces, with the bed's contact history
  return w;
}

std::string scene_fingerprint(const Scene& s) {
  // the parameters that change the physics of the run (output and stop keys may differ on resume);
  // with the bed density given, psi is not the run's (bed.material.rho carries the density)
  std::string out;
  const bool rho_given = s.explicitly_set.count("bed.material.rho") > 0;
  for (const auto& [k, v] : scene_parameters(s))
    if (k.rfind("output.", 0) != 0 && k.rfind("run.", 0) != 0 && k.rfind("regime.", 0) != 0 && k != "name" &&
        k != "settle.cache" && !(rho_given && k == "intruder.psi"))
      out += k + "=" + v + "\n";
  return out;
}

}  // namespace

bool is_floor_impact(const FloorImpactCheck& c) {
  const bool under = c.is_intruder || (c.dy < 0 && std::abs(c.dx) <= c.radius + c.grain);
  return c.kind == "overlap" && c.gap < floor_zone(c.grain, c.radius) && c.dt <= c.dt_limit && under;
}

Experiment::Experiment(const Scene& s, const PreparedBed& bed) : scene_(s), world_(make_world(s, bed)) {
  y0_ = intruder_release_height(bed.particles, s.release_x(), 0.5 * s.intruder_d());
  intruder_ = static_cast<std::uint32_t>(bed.particles.size());
  schedule();
}

Experiment::Experiment(const Scene& s, World<2, double>&& w) : scene_(s), world_(std::move(w)) {}

void Experiment::schedule() {
  R_ = 0.5 * scene_.intruder_d();
  mass_ = world_.particles().mass[world_.slot_of(intruder_)];
  const double dt = world_.dt();
  auto every = [&](double interval) { return std::max<std::int64_t>(1, std::llround(interval / dt)); };
  sample_every_ = every(scene_.output_kinematics_interval);
  frame_every_ = every(scene_.output_frame_interval);
  checkpoint_every_ = scene_.output_checkpoint_interval > 0 ? every(scene_.output_checkpoint_interval) : 0;
}

KinematicsSample Experiment::sample_now() const {
  const auto& p = world_.particles();
  const std::size_t i = world_.slot_of(intruder_);
  const auto c = world_.contacts_of(intruder_);
  KinematicsSample k;
  k.step = world_.step_count();
  k.time = world_.time();
  k.depth = y0_ - p.x[1][i];
  k.velocity = -p.v[1][i];
  k.acceleration = -world_.forces()[i].fy / mass_;
  k.force = c.fy;
  k.contacts = c.count;
  return k;
}

Frame Experiment::frame_now(const KinematicsSample& k) const {
  const auto& p = world_.particles();
  const std::size_t n = p.size();
  Frame f;
  f.step = world_.step_count();
  f.time = world_.time();
  f.id.resize(n);
  f.material.resize(n);
  f.radius.resize(n);
  f.x.resize(n);
  f.y.resize(n);
  f.vx.resize(n);
  f.vy.resize(n);
  f.w.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t id = p.id[i];
    f.id[id] = id;
    f.material[id] = p.type[i];
    f.radius[id] = p.radius[i];
    f.x[id] = p.x[0][i];
    f.y[id] = p.x[1][i];
    f.vx[id] = p.v[0][i];
    f.vy[id] = p.v[1][i];
    f.w[id] = p.w[0][i];
  }
  if (scene_.output_contacts || scene_.render_enabled)
    for (const auto& c : world_.recorded_contacts())
      f.contacts.push_back({c.id_i, c.id_j, c.wall, c.fn, c.ft, c.delta});
  for (const auto& wf : world_.wall_forces()) {
    f.wall_fx.push_back(wf[0]);
    f.wall_fy.push_back(wf[1]);
  }
  f.intruder = k;
  return f;
}

ExperimentResult Experiment::run(const ExperimentOptions& o) {
  using Clock = std::chrono::steady_clock;
  auto log = [&](const std::string& m) {
    if (o.log) o.log(m);
  };
  ExperimentResult res;
  res.dt = world_.dt();
  res.release_y = y0_;
  res.z_surface = y0_ - R_;
  res.bed_depth = res.z_surface;  // the floor is at 0
  const std::int64_t max_steps = std::llround(scene_.run_max_time / world_.dt());

  if (!started_) {
    // the release: frame 0 (contacts recorded by refresh_forces) and sample 0
    const KinematicsSample k = sample_now();
    samples_.push_back(k);
    if (o.sink) {
      o.sink->sample(k);
      Frame f = frame_now(k);
      contacts_written_ += static_cast<std::int64_t>(f.contacts.size());
      o.sink->frame(f);
    }
    ++frames_;
    started_ = true;
  }

  const auto t0 = Clock::now();
  auto last_flush = t0;
  const std::int64_t first_step = world_.step_count();
  // the stop rules on the state as it is: after every step, and once before the first, so a run
  // resumed from a checkpoint written on its stopping step (or its end re-run under new rules by
  // --again, on the samples it had) stops there instead of one step or one sample later
  auto stop_rules = [&] {
    bool st =
        arrested_ || (bottom_ && scene_.run_stop_at_bottom && world_.time() - bottom_time_ >= scene_.run_bounce_time);
    if (world_.step_count() >= max_steps) {
      res.time_limit = !arrested_ && !(bottom_ && scene_.run_stop_at_bottom);
      st = true;
    }
    return st;
  };
  // the arrest state from the samples under this scene's arrest keys: what a resumed run saved (the
  // loop derives it from the same samples by the same rule), or, for --again under changed keys,
  // re-derived either way
  moved_ = false;
  for (const KinematicsSample& k : samples_)
    if (std::abs(k.velocity) >= scene_.run_arrest_speed) moved_ = true;
  arrested_ = moved_ && at_rest(samples_, scene_.run_arrest_speed, scene_.run_arrest_time);
  bool stop = stop_rules();
  while (!stop) {
    const std::int64_t s = world_.step_count() + 1;
    const bool frame_due = s % frame_every_ == 0;
    // contact records only when a frame writes them or draws its chains
    try {
      world_.step(frame_due && o.sink && (scene_.output_contacts || scene_.render_enabled));
    } catch (const NumericalFailure& e) {
      // The floor impact: a heavy intruder arriving at 1-3 m/s squeezes the last grain layers
      // against the floor past the overlap guard (on the 8k map 5.6-26.5 mm above the floor, up to about
      // an intruder size at zeta = 3-5, the pair in the column under the intruder, at most 12 mm off its axis).
      // The run was sound until then, so it ends as having reached the floor, its regime classified
      // from the samples above the floor zone, and says so. Only then: the step within its stability
      // limit, the intruder inside the floor zone, and the failing particle (the intruder or a grain)
      // below the intruder's centre and at most R + one grain off its axis; anything else stays a
      // numerical failure. The end state is that of the failing step (deterministic, mid-step).
      const auto& p = world_.particles();
      const std::size_t si = world_.slot_of(intruder_);
      FloorImpactCheck fc;
      fc.kind = e.kind;
      fc.gap = p.x[1][si] - R_;
      fc.grain = scene_.bed_d_max();
      fc.radius = R_;
      fc.dt = world_.dt();
      fc.dt_limit = world_.limits().dt_limit;
      if (e.particle_id >= 0) {
        const std::size_t sf = world_.slot_of(static_cast<std::uint32_t>(e.particle_id));
        fc.is_intruder = sf == si;
        fc.dx = p.x[0][sf] - p.x[0][si];
        fc.dy = p.x[1][sf] - p.x[1][si];
      } else {
        fc.dy = 1;  // no particle named: not under the intruder
      }
      const double gap = fc.gap;
      if (!is_floor_impact(fc)) throw;
      if (!bottom_) {
        bottom_ = true;
        bottom_time_ = world_.time();
      }
      res.floor_impact = e.what();
      log("t = " + std::to_string(world_.time()) + " s: the intruder reached the floor (" + std::to_string(1e3 * gap) +
          " mm above it) and the run stopped at the impact: " + e.what());
      break;
    }
    if (s % sample_every_ == 0 || frame_due) {
      const KinematicsSample k = sample_now();
      if (s % sample_every_ == 0) {
        samples_.push_back(k);
        if (o.sink) o.sink->sample(k);
        // stop rules: arrested once it moved and its mean speed over the last arrest_time is below
        // arrest_speed (sim/regime.h, at_rest: a rattle at a fixed depth counts as at rest)
        if (std::abs(k.velocity) >= scene_.run_arrest_speed) {
          moved_ = true;
          below_since_ = -1;
        } else if (below_since_ < 0) {
          below_since_ = k.time;
        }
        if (moved_ && at_rest(samples_, scene_.run_arrest_speed, scene_.run_arrest_time)) arrested_ = true;
        if (o.progress) {
          res.steps = world_.step_count();
          res.time = world_.time();
          res.wall_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
          o.progress(res, k);
        }
      }
      if (frame_due) {
        ++frames_;
        if (o.sink) {
          Frame f = frame_now(k);
          contacts_written_ += static_cast<std::int64_t>(f.contacts.size());
          o.sink->frame(f);
        }
      }
    }
    // the floor: less than one grain (the largest bed diameter) left between the intruder and it;
    // a grain trapped there is crushed against the floor by the intruder's momentum, so "touching"
    // would come only after the overlap guard stops the run
    const auto& p = world_.particles();
    if (!bottom_ && p.x[1][world_.slot_of(intruder_)] - R_ < scene_.bed_d_max()) {
      bottom_ = true;
      bottom_time_ = world_.time();
      log("t = " + std::to_string(world_.time()) + " s: the intruder reached the floor");
    }
    stop = stop_rules();
    if ((o.stop && o.stop->load(std::memory_order_relaxed)) ||
        (o.stop_after_steps >= 0 && world_.step_count() - first_step >= o.stop_after_steps)) {
      res.interrupted = !stop;
      stop = true;
    }
    if (checkpoint_every_ > 0 && world_.step_count() % checkpoint_every_ == 0 && !o.checkpoint_path.empty()) {
      if (o.sink) o.sink->flush();
      ck_frames_ = frames_;
      ck_samples_ = static_cast<std::int64_t>(samples_.size());
      ck_contacts_ = contacts_written_;
      save_checkpoint(o.checkpoint_path);
      last_flush = Clock::now();
    }
    if (o.sink && std::chrono::duration<double>(Clock::now() - last_flush).count() > scene_.output_flush_interval) {
      o.sink->flush();
      last_flush = Clock::now();
    }
  }
  if (o.sink) o.sink->flush();
  if (res.interrupted && !o.checkpoint_path.empty()) {
    // Ctrl-C: a checkpoint here, so --resume continues from this very step
    ck_frames_ = frames_;
    ck_samples_ = static_cast<std::int64_t>(samples_.size());
    ck_contacts_ = contacts_written_;
    save_checkpoint(o.checkpoint_path);
  }

  if (scene_.numerics_frozen_far_field) {
    const double all = static_cast<double>(world_.particles().size()) * static_cast<double>(world_.step_count());
    char b[200];
    std::snprintf(b, sizeof b,
                  "frozen far field: %zu of %zu particles asleep at the end; %.4g of %.4g particle-steps "
                  "integrated (%.1f %%)",
                  world_.asleep_count(), world_.particles().size(), world_.awake_particle_steps(), all,
                  100 * world_.awake_particle_steps() / std::max(all, 1.0));
    log(b);
  }
  res.arrested = arrested_;
  res.reached_bottom = bottom_;
  res.steps = world_.step_count();
  res.time = world_.time();
  res.wall_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  res.samples = samples_;
  res.stages = world_.stage_times();
  res.state_hash = state_hash(world_);
  RegimeCriteria rc = scene_.regime;
  rc.bottom_exclusion = floor_zone(scene_.bed_d_max(), 0.5 * scene_.intruder_d());
  res.regime = classify(samples_, res.bed_depth, arrested_, bottom_, rc);
  return res;
}

// ---- checkpoints ------------------------------------------------------------------------------

void Experiment::save_checkpoint(const std::string& path) const {
  BinWriter w(path, kCheckpointMagic);
  w.str(scene_fingerprint(scene_));
  write_world(w, world_);  // the particles and the World, owner by owner (app/world_state.h)
  SaveFields sf{w};
  visit_runner_state(*this, sf);
  w.commit();
}

Experiment Experiment::from_checkpoint(const Scene& s, const std::string& path) {
  BinReader r(path, kCheckpointMagic);
  if (r.str() != scene_fingerprint(s))
    throw ParameterError(path + ": the checkpoint was written by a different scene (a physics parameter differs)");
  World<2, double> world = read_world(
      r, [&](std::vector<ParticleSpec<2>> specs) { return run_world_spec(s, std::move(specs)); },
      static_cast<std::size_t>(s.bed_count) + 1);
  Experiment e(s, std::move(world));
  LoadFields lf{r};
  visit_runner_state(e, lf);
  r.finish();
  if (e.intruder_ != static_cast<std::uint32_t>(s.bed_count) || e.frames_ < 1 || e.contacts_written_ < 0)
    throw StateFileError(path, "the runner's state is invalid (intruder id, frame or contact count)");
  e.started_ = true;
  e.ck_frames_ = e.frames_;
  e.ck_samples_ = static_cast<std::int64_t>(e.samples_.size());
  e.ck_contacts_ = e.contacts_written_;
  e.schedule();
  return e;
}

}  // namespace qs
