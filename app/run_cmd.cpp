// `quicksand run`: one experiment from a scene (or continued from its output folder), as a
// sequence of named steps: the scene and folder, the checks before any work, the claim on the
// folder, the start (or resume) of the experiment with its HDF5 file and live renderer, the
// stepping, the /result, the frames redrawn with one colour range, the plot and the MP4, the
// summary.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>

#include "app/bed_prep.h"
#include "app/cmd_util.h"
#include "app/commands.h"
#include "app/estimate.h"
#include "app/experiment.h"
#include "app/faults.h"
#include "app/h5md.h"
#include "app/plot_cmd.h"
#include "app/render_cmd.h"
#include "app/render_sink.h"
#include "app/scene.h"
#include "render/gl_build.h"
#include "render/render_options.h"
#include "sim/core.h"

namespace qs {

namespace {

namespace fs = std::filesystem;

class H5Sink final : public RunSink {
 public:
  explicit H5Sink(H5mdWriter&& w) : w_(std::move(w)) {}
  void sample(const KinematicsSample& s) override { w_.write_sample(s); }
  void frame(const Frame& f) override { w_.write_frame(f); }
  void flush() override { w_.flush(); }
  H5mdWriter& writer() { return w_; }

 private:
  H5mdWriter w_;
};

// Everything one `quicksand run` works with, filled in by the steps below in order.
struct RunJob {
  explicit RunJob(const RunOptions& opt) : o(opt) {}
  const RunOptions& o;
  Scene s;
  std::string source, text;  // where the scene came from (for messages); the scene file verbatim ("" if none)
  bool resume = false;       // continuing the run in outdir
  bool output = true;        // writing files (not --no-output)
  std::string outdir, h5, ck;
  ClaimedFolder claim;
  std::unique_ptr<Experiment> exp;
  std::unique_ptr<H5Sink> sink;
  std::unique_ptr<RenderSink> renderer;  // live pictures (render.enabled), or none
  std::int64_t step0 = 0;                // the step the stepping starts from (a resumed run's checkpoint)

  std::string frames_dir() const { return (fs::path(outdir) / "frames").string(); }
  void say(const std::string& m) const {
    if (o.quiet) return;
    std::printf("%s\n", m.c_str());
    std::fflush(stdout);
  }
};

// The scene and the output folder: a resumed run's own scene.toml, or the scene (file or the
// built-in quick scene) with --set, in -o or out/<scene name>.
void resolve_scene_and_folder(RunJob& j) {
  j.resume = !j.o.resume.empty();
  if (j.o.again && !j.resume) throw ParameterError("--again goes with --resume DIR (it re-runs a run's end)");
  if (j.resume) {
    if (!j.o.scene.empty() || !j.o.sets.empty())
      throw ParameterError("--resume continues a run with its own scene: give no scene file and no --set");
    j.outdir = j.o.resume;
    const std::string sp = (fs::path(j.outdir) / "scene.toml").string();
    if (!fs::exists(sp))
      throw ParameterError("--resume " + j.outdir + ": no scene.toml there (not a quicksand output folder?)");
    RunOptions r;
    r.scene = sp;
    r.threads = j.o.threads;
    j.s = resolve_scene(r, j.source, j.text);
  } else {
    j.s = resolve_scene(j.o, j.source, j.text);
    j.outdir = j.o.outdir.empty() ? (fs::path("out") / j.s.name).string() : j.o.outdir;
  }
  j.output = !j.o.no_output;
  j.h5 = (fs::path(j.outdir) / "run.h5").string();
  j.ck = (fs::path(j.outdir) / "checkpoint.bin").string();
}

// Everything checked before any work: pictures can be drawn, the folders can be written, the
// work fits. Then the output folder is claimed, atomically (mkdir) and locked, before the bed is
// prepared: a second run on it is refused at once.
void check_and_claim(RunJob& j) {
  const Scene& s = j.s;
  if (!kWithGl && j.output && s.render_enabled)  // before anything is run or written (the bed cache included)
    no_gl(j.resume
              ? "set render.enabled = false in " + (fs::path(j.outdir) / "scene.toml").string() + " or rebuild with GL"
              : "set render.enabled = false (--set render.enabled=false) or rebuild with GL");
  if (j.output && !j.resume) check_writable_folder(j.outdir, "output folder");
  check_writable_folder(s.settle_cache, "settle.cache");
  const WorkEstimate est = estimate_work(s, true, j.source);
  check_work(est, j.o.force);
  if (j.output)
    j.claim = ClaimedFolder::claim(j.outdir, j.resume || j.o.overwrite,
                                   "output folder " + j.outdir +
                                       " exists; refusing to overwrite it (give --overwrite, or "
                                       "--resume " +
                                       j.outdir + " to continue it)",
                                   [&j](const std::string& m) { j.say(m); });
  if (!j.resume) j.say("quicksand " + std::string(kVersion) + ": scene '" + s.name + "' (" + j.source + ")");
  j.say(est.text());
}

// The live renderer, with the options and box `quicksand render` uses on the file (so the two
// agree); none without output or with render.enabled = false. A missing GL backend stops here.
void start_renderer(RunJob& j, double box_w, double box_h, std::int64_t first, std::vector<double> origin = {}) {
  if (!j.output || !j.s.render_enabled) return;
  // the colour range: NaN when auto (a preview; the frames are redrawn at the end)
  j.renderer = std::make_unique<RenderSink>(render_options(j.s), j.s.render_gl, box_w, box_h, j.frames_dir(), first,
                                            std::move(origin));
}

// A resumed run whose /result says it finished is not run again.
bool already_finished(const RunJob& j) {
  if (!fs::exists(j.h5)) return false;
  const auto res = H5mdReader(j.h5).result();
  std::string outcome, interrupted;
  for (const auto& [k, v] : res) {
    if (k == "outcome") outcome = v;
    if (k == "interrupted") interrupted = v;
  }
  return !res.empty() && (outcome == "finished" || (outcome.empty() && interrupted == "false"));
}

// --resume: the experiment from its checkpoint, the renderer numbering on from the frames
// written, the HDF5 file reopened at the checkpoint's counts.
void resume_experiment(RunJob& j) {
  if (!fs::exists(j.ck))
    throw ParameterError("--resume " + j.outdir + ": no checkpoint.bin (the run wrote none yet; start it again)");
  j.exp = std::make_unique<Experiment>(Experiment::from_checkpoint(j.s, j.ck));
  // --again of a finished run: once its checkpoint loads, until the re-run ends the file says it is
  // running, so a re-run that is killed is resumed, not taken as finished
  if (j.o.again) H5mdWriter::write_result(j.h5, {{"outcome", "running"}, {"interrupted", "true"}});
  {
    const H5mdReader rd(j.h5);
    const RunMeta m = rd.meta();
    const auto tops = rd.box_tops();
    const std::int64_t k0 = j.exp->checkpoint_frames();
    start_renderer(j, m.box_width, k0 > 0 && k0 <= static_cast<std::int64_t>(tops.size()) ? tops[k0 - 1] : m.box_height,
                   k0, origin_heights(rd));
  }
  j.sink = std::make_unique<H5Sink>(H5mdWriter::reopen(
      j.h5, {j.exp->checkpoint_frames(), j.exp->checkpoint_samples(), j.exp->checkpoint_contacts()}));
  j.say("resuming '" + j.s.name + "' from step " + std::to_string(j.exp->world().step_count()) +
        " (t = " + g4(j.exp->world().time()) + " s)");
}

// The run's metadata for the HDF5 file: the scene, the code, the box and the particles.
RunMeta run_metadata(const RunJob& j, double box_top) {
  const Scene& s = j.s;
  RunMeta m;
  m.parameters = scene_parameters(s);
  for (const SceneKey& k : scene_keys())
    if (k.type == SceneKey::text) m.text_parameters.insert(k.key);
  m.scene_text = j.text.empty() ? scene_toml(s) : j.text;
  m.code_version = kVersion;
  m.seed = s.bed_seed;
  m.box_width = s.bed_width;
  m.box_height = box_top;
  m.material_names = {"bed", "intruder", "wall"};
  m.wall_names = {"floor", "left", "right"};
  m.intruder_id = j.exp->intruder_id();
  m.n_particles = j.exp->world().particles().size();
  m.write_contacts = s.output_contacts;
  m.z_surface = j.exp->release_y() - 0.5 * s.intruder_d();
  m.dt = j.exp->world().dt();
  return m;
}

// A new run: the bed prepared (or reused from the cache), the experiment, the renderer, and only
// then the output folder's files (--overwrite replaces what a run writes there, nothing else).
void start_experiment(RunJob& j) {
  const PreparedBed bed = prepare_bed(j.s, [&j](const std::string& m) { j.say(m); });
  j.exp = std::make_unique<Experiment>(j.s, bed);
  double top = 0;
  for (const auto& p : bed.particles) top = std::max(top, p.x[1] + p.radius);
  start_renderer(j, j.s.bed_width, top, 0);  // before any file is written
  if (!j.output) return;
  if (fs::exists(j.outdir)) {
    for (const char* f : {"run.h5", "run.xdmf", "run.xdmf.h5", "checkpoint.bin", "scene.toml", "checkpoint.bin.tmp",
                          "kinematics.png", "run.mp4"})
      fs::remove(fs::path(j.outdir) / f);
    fs::remove_all(j.frames_dir());
  }
  write_text_file((fs::path(j.outdir) / "scene.toml").string(), scene_toml(j.s));
  j.sink = std::make_unique<H5Sink>(H5mdWriter::create(j.h5, run_metadata(j, top)));
  j.claim.keep();  // the folder holds a run now
}

// The intruder and the time step, as the run is about to start.
void describe_start(const RunJob& j) {
  const Scene& s = j.s;
  const auto& w = j.exp->world();
  j.say("intruder: d_i = " + g4(s.intruder_d()) + " m, rho_i = " + g4(s.intruder_material.rho) +
        " kg/m^3, psi = " + g4(s.intruder_material.rho / s.bed_density()) +
        "; released at rest touching the free surface z_s = " + g4(j.exp->release_y() - 0.5 * s.intruder_d()) + " m");
  j.say("time step dt = " + g4(w.dt()) + " s (" + s.time_rule + " rule, fraction " + g4(s.time_dt_fraction) +
        "; Rayleigh time " + g4(w.limits().rayleigh_min) + " s); kinematics every " +
        std::to_string(j.exp->sample_every()) + " steps, frames every " + std::to_string(j.exp->frame_every()) +
        " steps");
}

// Steps the experiment to its end (or SIGINT / SIGTERM), with a progress line (every 0.5 s on a
// terminal, every 10 s otherwise). On a numerical failure the file's /result says why it ended.
ExperimentResult step_experiment(RunJob& j) {
  const auto& w = j.exp->world();
  TeeSink tee(j.sink.get(), j.renderer.get());
  const bool tty = isatty(STDOUT_FILENO);
  auto last = Clock::now();
  ExperimentOptions eo;
  eo.sink = j.sink || j.renderer ? static_cast<RunSink*>(&tee) : nullptr;
  eo.checkpoint_path = j.output ? j.ck : "";
  eo.stop = &stop_flag();
  eo.log = [&j](const std::string& m) { j.say(m); };
  const double n = static_cast<double>(w.particles().size());
  j.step0 = w.step_count();
  eo.progress = [&](const ExperimentResult& r, const KinematicsSample& k) {
    if (j.o.quiet || seconds_since(last) < (tty ? 0.5 : 10.0)) return;
    last = Clock::now();
    const double rate = (r.steps - j.step0) / std::max(r.wall_seconds, 1e-9);
    const double eta = (j.s.run_max_time - r.time) / r.dt / rate;
    std::printf("%st = %.4f s  depth %.2f mm  v %.3f m/s  %.3g steps/s (%.3g particle-steps/s)  ETA <= %.0f s%s",
                tty ? "\r" : "", r.time, 1e3 * k.depth, k.velocity, rate, rate * n, eta, tty ? "   " : "\n");
    std::fflush(stdout);
  };
  ExperimentResult r;
  try {
    r = j.exp->run(eo);
  } catch (const NumericalFailure& e) {
    if (j.renderer) j.renderer->close();
    if (j.sink) {
      j.sink->writer().close();
      H5mdWriter::write_result(j.h5, {{"outcome", "failed"},
                                      {"reason", std::string("numerical failure: ") + e.what()},
                                      {"steps", std::to_string(w.step_count())},
                                      {"time", g4(w.time())}});
    }
    throw;
  }
  if (j.renderer) {
    j.renderer->close();
    j.say("rendered " + std::to_string(j.renderer->frames_rendered()) + " frames to " + j.frames_dir() +
          " on the render thread (" + g4(j.renderer->render_seconds()) + " s of drawing and PNG encoding, " +
          std::to_string(j.renderer->waits()) + " waits of the simulation for a full queue)");
  }
  if (!j.o.quiet && tty) std::printf("\n");
  return r;
}

double particle_steps_per_s(const RunJob& j, const ExperimentResult& r) {
  return static_cast<double>(j.exp->world().particles().size()) * (r.steps - j.step0) / r.wall_seconds;
}

// The file's /result: how the run ended, its regime and figures, its cost.
void write_results(RunJob& j, const ExperimentResult& r) {
  if (!j.sink) return;
  j.sink->writer().close();
  std::vector<std::pair<std::string, std::string>> res = {
      {"outcome", r.interrupted ? "interrupted" : "finished"},
      {"regime", regime_name(r.regime.regime)},
      {"reason", r.interrupted ? "interrupted by " + signal_name() + " at t = " + g4(r.time) +
                                     " s (`quicksand run --resume " + j.outdir + "` continues it)"
                 : r.floor_impact.empty()
                     ? r.regime.reason
                     : r.regime.reason + "; the run stopped at the floor impact: " + r.floor_impact},
      {"z_max", full(r.regime.z_max)},
      {"v_peak", full(r.regime.v_peak)},
      {"v_terminal", full(r.regime.v_terminal)},
      {"arrested", r.arrested ? "true" : "false"},
      {"reached_bottom", r.reached_bottom ? "true" : "false"},
      {"interrupted", r.interrupted ? "true" : "false"},
      {"steps", std::to_string(r.steps)},
      {"time", full(r.time)},
      {"bed_depth", full(r.bed_depth)},
      {"dt", full(r.dt)},
      {"wall_seconds", full(r.wall_seconds)},
      {"particle_steps_per_s", full(particle_steps_per_s(j, r))},
      {"state_hash", hash_hex(r.state_hash)}};
  for (int st = 0; st < kNumStages; ++st)
    res.emplace_back(std::string("stage_seconds.") + stage_name(st), full(r.stages.seconds[st]));
  H5mdWriter::write_result(j.h5, res, {"regime", "reason", "state_hash"});  // text, even if it reads as a number
}

// render.color_range = auto for speed or vy: now that the kinematics are known, every frame is
// redrawn with one range for the run.
void redraw_frames_with_one_range(const RunJob& j, const ExperimentResult& r) {
#if QS_WITH_GL
  const Scene& s = j.s;
  if (!j.renderer || !j.sink || r.interrupted || !std::isnan(s.render_color_lo) ||
      (s.render_color_by != "speed" && s.render_color_by != "vy"))
    return;
  const H5mdReader rd(j.h5);
  const auto range = run_color_range(s.render_color_by, s.render_color_lo, s.render_color_hi, rd.samples());
  RenderOptions ro = render_options(s);
  ro.range_min = range[0];
  ro.range_max = range[1];
  const auto t0 = Clock::now();
  const std::int64_t nf = render_frames(rd, ro, s.render_gl, j.frames_dir(), 0, rd.counts().frames - 1, 1, nullptr);
  j.say("redrew " + std::to_string(nf) + " frames with one colour range for the run, " + s.render_color_by + " " +
        full(range[0]) + " .. " + full(range[1]) + " m/s (render.color_range = auto), in " + g4(seconds_since(t0)) +
        " s");
#else
  (void)j, (void)r;
#endif
}

// OUTDIR/kinematics.png, and OUTDIR/run.mp4 of the frames if ffmpeg is installed (render.mp4).
void plot_and_movie(const RunJob& j, const ExperimentResult& r) {
  if (!j.renderer || r.interrupted) return;
  const Scene& s = j.s;
  const std::string plot = (fs::path(j.outdir) / "kinematics.png").string();
  fs::remove(plot);
  cmd_plot({j.h5}, plot, s.render_gl, 1600, 700);
  if (!s.render_mp4) return;
  if (!have_ffmpeg()) {
    j.say("no MP4: ffmpeg is not installed (apt-get install ffmpeg); the PNG frames are in " + j.frames_dir());
    return;
  }
  const std::string mp4 = (fs::path(j.outdir) / "run.mp4").string();
  std::vector<std::int64_t> frames;  // every frame of the file, each PNG named by its index
  for (std::int64_t k = 0; k < H5mdReader(j.h5).counts().frames; ++k) frames.push_back(k);
  j.say(encode_mp4(j.frames_dir(), frames, s.render_fps, mp4) ? "wrote " + mp4
                                                              : "ffmpeg failed; no MP4 (the PNG frames are complete)");
}

// The summary: how it ended, the regime and figures, where the output is, the stage timings.
void print_summary(const RunJob& j, const ExperimentResult& r) {
  std::printf(
      "%s after %.4f s simulated, %lld steps, %.1f s wall (%.3g particle-steps/s); state hash %s\n",
      r.interrupted ? "interrupted" : "done", r.time, static_cast<long long>(r.steps), r.wall_seconds,
      static_cast<double>(j.exp->world().particles().size()) * (r.steps - j.step0) / std::max(r.wall_seconds, 1e-9),
      hash_hex(r.state_hash).c_str());
  std::printf(
      "regime: %s; Z_max = %.2f mm (%.2f d_i), peak speed %.3f m/s%s\n  %s\n", regime_name(r.regime.regime),
      1e3 * r.regime.z_max, r.regime.z_max / j.s.intruder_d(), r.regime.v_peak,
      r.regime.regime == Regime::terminal_velocity ? (", v_t = " + g4(r.regime.v_terminal) + " m/s").c_str() : "",
      r.regime.reason.c_str());
  if (j.output)
    std::printf("output: %s (open %s in ParaView; `quicksand info %s`)\n", j.h5.c_str(),
                (fs::path(j.outdir) / "run.xdmf").string().c_str(), j.h5.c_str());
  print_stages(j.exp->world(), r.stages.total());
}

}  // namespace

int cmd_run(const RunOptions& o) {
  install_signal_handlers();
  RunJob j(o);
  resolve_scene_and_folder(j);
  check_and_claim(j);
  if (j.resume) {
    if (already_finished(j)) {
      if (!j.o.again) {
        std::printf("the run in %s is finished (its /result is written); nothing to resume (--again re-runs its end)\n",
                    j.outdir.c_str());
        return 0;
      }
      j.say("the run in " + j.outdir +
            " is finished; --again: from its last checkpoint to its end again, its result replaced");
    }
    resume_experiment(j);
  } else {
    start_experiment(j);
  }
  describe_start(j);
  const ExperimentResult r = step_experiment(j);
  write_results(j, r);
  redraw_frames_with_one_range(j, r);
  plot_and_movie(j, r);
  print_summary(j, r);
  return r.interrupted ? interrupted_exit_code() : 0;
}

}  // namespace qs
