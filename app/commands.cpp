#include "app/commands.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <numbers>
#include <sstream>

#include "app/bed_prep.h"
#include "app/estimate.h"
#include "app/experiment.h"
#include "app/export.h"
#include "app/export_mda.h"
#include "app/faults.h"
#include "app/h5md.h"
#include "app/lammps_data.h"
#include "app/plot_cmd.h"
#include "app/render_sink.h"
#include "app/scene.h"
#include "render/gl_build.h"
#include "render/png.h"
#include "render/render_options.h"
#include "sim/core.h"
#include "sim/world.h"
#if QS_WITH_GL
#include "render/frame_renderer.h"
#include "render/gl_context.h"
#endif

namespace qs {

inline constexpr const char* kVersion = QS_VERSION;  // project(VERSION) in CMakeLists.txt

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

template <class W>
double max_speed(const W& w) {
  const auto& p = w.particles();
  double v2 = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    v2 = std::max(v2, double(p.v[0][i]) * p.v[0][i] + double(p.v[1][i]) * p.v[1][i]);
  return std::sqrt(v2);
}

template <class W>
void print_stages(const W& w, double wall) {
  const auto& st = w.stage_times();
  std::printf("stage timings (s, share of stepping):");
  for (int s = 0; s < kNumStages; ++s)
    std::printf(" %s %.3f (%.0f%%)", stage_name(s), st.seconds[s], 100.0 * st.seconds[s] / std::max(wall, 1e-12));
  std::printf("\n");
}

}  // namespace

std::int64_t peak_rss_bytes() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) {
      std::istringstream ls(line.substr(6));
      std::int64_t kb = 0;
      ls >> kb;
      return kb * 1024;
    }
  return 0;
}

std::string version_text() { return std::string("quicksand ") + kVersion + " (" + gl_build_summary() + ")"; }

int cmd_keys(const RunOptions& o) {
  Scene d;
  if (o.scene.empty() && o.sets.empty()) {
    d = quick_scene();
    std::printf(
        "# the built-in quick scene (`quicksand run` without a scene file); `quicksand keys FILE` prints a "
        "scene's values; keys a file leaves out take the paper's defaults\n");
  } else {
    std::string source, text;
    d = resolve_scene(o, source, text);
    std::printf("# the values of %s\n", source.c_str());
  }
  for (const SceneKey& k : scene_keys())
    std::printf("%-34s = %-14s %s\n", k.key.c_str(), k.get(d).c_str(), k.help.c_str());
  return 0;
}

Scene resolve_scene(const RunOptions& o, std::string& source, std::string& text) {
  Scene s;
  if (o.scene.empty()) {
    s = quick_scene();
    source = "built-in quick scene";
  } else {
    text = read_scene_file(o.scene);  // not a folder, device, empty or oversize file
    s = parse_scene(text, o.scene);
    source = o.scene;
  }
  for (const std::string& a : o.sets) apply_setting(s, a);
  if (!o.gl.empty()) apply_setting(s, "render.gl=" + o.gl);
  if (o.threads >= 0) apply_setting(s, "run.threads=" + std::to_string(o.threads));
  validate_scene(s, source);
  return s;
}

// The scene as TOML: every key given in the file or with --set (so re-reading it gives the same
// scene), for the output folder and for --resume.
std::string scene_toml(const Scene& s) {
  std::string out = "# resolved by quicksand: every key that was set explicitly\n";
  for (const SceneKey& k : scene_keys()) {
    if (!s.explicitly_set.count(k.key)) continue;
    const std::string v = k.get(s);
    out += k.key + " = " + (k.type == SceneKey::text ? "\"" + v + "\"" : v) + "\n";
  }
  if (!s.explicitly_set.count("name")) out += "name = \"" + s.name + "\"\n";
  return out;
}

namespace {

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

// shortest round-trip text: a number stored in /result keeps every bit
std::string full(double v) {
  char b[32];
  auto r = std::to_chars(b, b + sizeof b, v);
  return std::string(b, r.ptr);
}

std::string g4(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

// the final state's hash (ExperimentResult::state_hash) as 16 hex digits
std::string hash_hex(std::uint64_t h) {
  char b[24];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
  return b;
}

}  // namespace

std::vector<double> origin_heights(const H5mdReader& rd);

// The colour range of a run's pictures: `lo, hi` when given (render.color_range); when auto, for
// speed and vy one range for the whole run from its kinematics (0 .. the intruder's peak |v|, or
// -peak .. peak), so one colour is one speed in every frame; NaN, NaN (each frame's own) otherwise.
std::array<double, 2> run_color_range(const std::string& color_by, double lo, double hi,
                                      const std::vector<KinematicsSample>& samples) {
  if (!std::isnan(lo)) return {lo, hi};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (color_by != "speed" && color_by != "vy") return {nan, nan};
  double peak = 0;
  for (const auto& k : samples) peak = std::max(peak, std::abs(k.velocity));
  if (!(peak > 0)) peak = 1e-3;  // nothing moved: a 1 mm/s scale, every grain at its low end
  return color_by == "speed" ? std::array<double, 2>{0.0, peak} : std::array<double, 2>{-peak, peak};
}

#if QS_WITH_GL
// Draws frames first..last (every `every`) of `rd` into outdir/frame_NNNNNN.png, numbered from `index`.
std::int64_t render_frames(const H5mdReader& rd, const RenderOptions& ro, const std::string& gl,
                           const std::string& outdir, std::int64_t first, std::int64_t last, std::int64_t every,
                           std::int64_t index, std::string* backend, bool* interrupted = nullptr) {
  namespace fs = std::filesystem;
  const RunMeta m = rd.meta();
  auto ctx = make_gl_context(gl, ro.width, ro.height);
  FrameRenderer fr(*ctx, ro, m.box_width, m.box_height);
  if (ro.color_by == "layer") fr.set_origin_heights(origin_heights(rd));
  const std::vector<double> tops = rd.box_tops();
  std::int64_t n = 0;
  for (std::int64_t k = first; k <= last; k += every) {
    if (stop_requested()) {  // SIGINT / SIGTERM: every PNG written so far is whole
      if (interrupted) *interrupted = true;
      break;
    }
    fr.set_box_height(tops.at(static_cast<std::size_t>(k)));
    const Image img = fr.render(rd.frame(k));
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06lld.png", static_cast<long long>(index + n++));
    write_png(
        (fs::path(outdir) / name).string(), img, 1,
        {{"Software", std::string("quicksand ") + kVersion}, {"Source", rd.path()}, {"Frame", std::to_string(k)}});
  }
  if (backend) *backend = ctx->backend();
  return n;
}
#endif

// every particle's height in frame 0 (the release), by id: the origin layer of the "layer" colouring
std::vector<double> origin_heights(const H5mdReader& rd) {
  const Frame f0 = rd.frame(0);
  std::vector<double> y(f0.id.size(), 0.0);
  for (std::size_t k = 0; k < f0.id.size(); ++k)
    if (f0.id[k] < y.size()) y[f0.id[k]] = f0.y[k];
  return y;
}

int cmd_bed(const RunOptions& o) {
  install_signal_handlers();
  std::string source, text;
  const Scene s = resolve_scene(o, source, text);
  // everything checked before any work: the cache can be written, the work fits
  check_writable_folder(s.bed_cache, "settle.cache");
  const WorkEstimate est = estimate_work(s, false, source);
  check_work(est, o.force);
  std::printf("%s\n", est.text().c_str());
  const auto t0 = Clock::now();
  const PreparedBed b = prepare_bed(s, [](const std::string& m) {
    std::printf("%s\n", m.c_str());
    std::fflush(stdout);
  });
  const double R = 0.5 * s.intruder_d();
  const double y0 = intruder_release_height(b.particles, 0.5 * s.bed_width, R);
  std::printf(
      "bed %s: %zu particles at rho_p = %.4g kg/m^3, %s; free surface z_s = %.5f m (intruder release at %.5f m); "
      "top-layer mean over +-2 d_p %.5f m%s; %.1f s\n",
      b.key.c_str(), b.particles.size(), b.density, b.report.settled ? "settled" : "NOT settled", y0 - R, y0,
      surface_top_mean(b.particles, 0.5 * s.bed_width, 2 * s.bed_diameter, s.bed_diameter),
      b.surface_shift != 0 ? (", re-equilibration moved the surface by " + g4(1e3 * b.surface_shift) + " mm").c_str()
                           : "",
      seconds_since(t0));
  return 0;
}

int cmd_run(const RunOptions& o) {
  namespace fs = std::filesystem;
  install_signal_handlers();
  std::string source, text;
  Scene s;
  std::string outdir;
  const bool resume = !o.resume.empty();
  if (resume) {
    if (!o.scene.empty() || !o.sets.empty())
      throw ParameterError("--resume continues a run with its own scene: give no scene file and no --set");
    outdir = o.resume;
    const std::string sp = (fs::path(outdir) / "scene.toml").string();
    if (!fs::exists(sp))
      throw ParameterError("--resume " + outdir + ": no scene.toml there (not a quicksand output folder?)");
    RunOptions r;
    r.scene = sp;
    r.threads = o.threads;
    s = resolve_scene(r, source, text);
  } else {
    s = resolve_scene(o, source, text);
    outdir = o.outdir.empty() ? (fs::path("out") / s.name).string() : o.outdir;
  }
  const bool output = !o.no_output;
  if (!kWithGl && output && s.render)  // before anything is run or written (the bed cache included)
    no_gl(resume ? "set render.enabled = false in " + (fs::path(outdir) / "scene.toml").string() + " or rebuild with GL"
                 : "set render.enabled = false (--set render.enabled=false) or rebuild with GL");
  const std::string h5 = (fs::path(outdir) / "run.h5").string();
  const std::string ck = (fs::path(outdir) / "checkpoint.bin").string();
  auto say = [&](const std::string& m) {
    if (o.quiet) return;
    std::printf("%s\n", m.c_str());
    std::fflush(stdout);
  };
  // everything checked before any work: the folders can be written, the work fits
  if (output && !resume) check_writable_folder(outdir, "output folder");
  check_writable_folder(s.bed_cache, "settle.cache");
  const WorkEstimate est = estimate_work(s, true, source);
  check_work(est, o.force);
  // the output folder is claimed now, atomically (mkdir) and locked, before the bed is prepared:
  // a second run on it is refused at once
  ClaimedFolder claim;
  if (output)
    claim = ClaimedFolder::claim(outdir, resume || o.overwrite,
                                 "output folder " + outdir +
                                     " exists; refusing to overwrite it (give --overwrite, or "
                                     "--resume " +
                                     outdir + " to continue it)",
                                 say);
  if (!resume) say("quicksand " + std::string(kVersion) + ": scene '" + s.name + "' (" + source + ")");
  if (!o.quiet) say(est.text());

  std::unique_ptr<Experiment> exp;
  std::unique_ptr<H5Sink> sink;
  // live rendering, with the options and box `quicksand render` uses on the file (so the two agree)
  std::unique_ptr<RenderSink> renderer;
  auto make_renderer = [&](double box_w, double box_h, std::int64_t first, std::vector<double> origin = {}) {
    if (!output || !s.render) return;
    RenderOptions ro;
    ro.width = s.render_width;
    ro.height = s.render_height;
    ro.color_by = s.render_color_by;
    ro.camera = s.render_camera;
    ro.zoom = s.render_zoom;
    ro.chain_threshold = s.render_chain_threshold;
    ro.chain_force = s.render_chain_force;
    ro.range_min = s.render_color_lo;  // NaN (auto): a preview; the frames are redrawn at the end
    ro.range_max = s.render_color_hi;
    renderer = std::make_unique<RenderSink>(ro, s.render_gl, box_w, box_h, (fs::path(outdir) / "frames").string(),
                                            first, std::move(origin));
  };
  if (resume) {
    if (fs::exists(h5)) {  // a finished run is not run again
      const auto res = H5mdReader(h5).result();
      std::string outcome, interrupted;
      for (const auto& [k, v] : res) {
        if (k == "outcome") outcome = v;
        if (k == "interrupted") interrupted = v;
      }
      if (!res.empty() && (outcome == "finished" || (outcome.empty() && interrupted == "false"))) {
        std::printf("the run in %s is finished (its /result is written); nothing to resume\n", outdir.c_str());
        return 0;
      }
    }
    if (!fs::exists(ck))
      throw ParameterError("--resume " + outdir + ": no checkpoint.bin (the run wrote none yet; start it again)");
    exp = std::make_unique<Experiment>(Experiment::from_checkpoint(s, ck));
    {
      const H5mdReader rd(h5);
      const RunMeta m = rd.meta();
      const auto tops = rd.box_tops();
      const std::int64_t k0 = exp->checkpoint_frames();
      make_renderer(m.box_width, k0 > 0 && k0 <= static_cast<std::int64_t>(tops.size()) ? tops[k0 - 1] : m.box_height,
                    k0, origin_heights(rd));
    }
    sink = std::make_unique<H5Sink>(
        H5mdWriter::reopen(h5, {exp->checkpoint_frames(), exp->checkpoint_samples(), exp->checkpoint_contacts()}));
    say("resuming '" + s.name + "' from step " + std::to_string(exp->world().step_count()) +
        " (t = " + g4(exp->world().time()) + " s)");
  } else {
    const PreparedBed bed = prepare_bed(s, say);
    exp = std::make_unique<Experiment>(s, bed);
    double top = 0;
    for (const auto& p : bed.particles) top = std::max(top, p.x[1] + p.radius);
    make_renderer(s.bed_width, top, 0);  // before any file is written: a missing GL backend stops here
    if (output) {
      // the folder is made only now, when the scene is known to run
      if (fs::exists(outdir)) {  // --overwrite: replace what a run writes there, nothing else
        for (const char* f : {"run.h5", "run.xdmf", "run.xdmf.h5", "checkpoint.bin", "scene.toml", "checkpoint.bin.tmp",
                              "kinematics.png", "run.mp4"})
          fs::remove(fs::path(outdir) / f);
        fs::remove_all(fs::path(outdir) / "frames");
      }
      write_text_file((fs::path(outdir) / "scene.toml").string(), scene_toml(s));
      RunMeta m;
      m.parameters = scene_parameters(s);
      for (const SceneKey& k : scene_keys())
        if (k.type == SceneKey::text) m.text_parameters.insert(k.key);
      m.scene_text = text.empty() ? scene_toml(s) : text;
      m.code_version = kVersion;
      m.seed = s.seed;
      m.box_width = s.bed_width;
      m.box_height = top;
      m.material_names = {"bed", "intruder", "wall"};
      m.wall_names = {"floor", "left", "right"};
      m.intruder_id = exp->intruder_id();
      m.n_particles = exp->world().particles().size();
      m.write_contacts = s.write_contacts;
      m.z_surface = exp->release_y() - 0.5 * s.intruder_d();
      m.dt = exp->world().dt();
      sink = std::make_unique<H5Sink>(H5mdWriter::create(h5, m));
      claim.keep();  // the folder holds a run now
    }
  }
  TeeSink tee(sink.get(), renderer.get());
  const auto& w = exp->world();
  say("intruder: d_i = " + g4(s.intruder_d()) + " m, rho_i = " + g4(s.intruder_material.rho) +
      " kg/m^3, psi = " + g4(s.intruder_material.rho / s.bed_density()) +
      "; released at rest touching the free surface z_s = " + g4(exp->release_y() - 0.5 * s.intruder_d()) + " m");
  say("time step dt = " + g4(w.dt()) + " s (" + s.dt_rule + " rule, fraction " + g4(s.dt_fraction) +
      "; Rayleigh time " + g4(w.limits().rayleigh_min) + " s); kinematics every " +
      std::to_string(exp->sample_every()) + " steps, frames every " + std::to_string(exp->frame_every()) + " steps");

  const bool tty = isatty(STDOUT_FILENO);
  auto last = Clock::now();
  ExperimentOptions eo;
  eo.sink = sink || renderer ? static_cast<RunSink*>(&tee) : nullptr;
  eo.checkpoint_path = output ? ck : "";
  eo.stop = &stop_flag();
  eo.log = say;
  const std::int64_t n = static_cast<std::int64_t>(w.particles().size());
  const std::int64_t step0 = w.step_count();
  eo.progress = [&](const ExperimentResult& r, const KinematicsSample& k) {
    if (o.quiet || seconds_since(last) < (tty ? 0.5 : 10.0)) return;
    last = Clock::now();
    const double rate = (r.steps - step0) / std::max(r.wall_seconds, 1e-9);
    const double eta = (s.max_time - r.time) / r.dt / rate;
    std::printf("%st = %.4f s  depth %.2f mm  v %.3f m/s  %.3g steps/s (%.3g particle-steps/s)  ETA <= %.0f s%s",
                tty ? "\r" : "", r.time, 1e3 * k.depth, k.velocity, rate, rate * n, eta, tty ? "   " : "\n");
    std::fflush(stdout);
  };
  ExperimentResult r;
  try {
    r = exp->run(eo);
  } catch (const NumericalFailure& e) {
    // the file says why it ended: /result outcome = failed, with the message
    if (renderer) renderer->close();
    if (sink) {
      sink->writer().close();
      H5mdWriter::write_result(h5, {{"outcome", "failed"},
                                    {"reason", std::string("numerical failure: ") + e.what()},
                                    {"steps", std::to_string(exp->world().step_count())},
                                    {"time", g4(exp->world().time())}});
    }
    throw;
  }
  if (renderer) {
    renderer->close();
    say("rendered " + std::to_string(renderer->frames_rendered()) + " frames to " +
        (fs::path(outdir) / "frames").string() + " on the render thread (" + g4(renderer->render_seconds()) +
        " s of drawing and PNG encoding, " + std::to_string(renderer->waits()) +
        " waits of the simulation for a full queue)");
  }
  if (!o.quiet && tty) std::printf("\n");

  if (sink) {
    sink->writer().close();
    std::vector<std::pair<std::string, std::string>> res = {
        {"outcome", r.interrupted ? "interrupted" : "finished"},
        {"regime", regime_name(r.regime.regime)},
        {"reason", r.interrupted ? "interrupted by " + signal_name() + " at t = " + g4(r.time) +
                                       " s (`quicksand run --resume " + outdir + "` continues it)"
                                 : r.regime.reason},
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
        {"particle_steps_per_s", full(n * (r.steps - step0) / r.wall_seconds)},
        {"state_hash", hash_hex(r.state_hash)}};
    for (int st = 0; st < kNumStages; ++st)
      res.emplace_back(std::string("stage_seconds.") + stage_name(st), full(r.stages.seconds[st]));
    H5mdWriter::write_result(h5, res, {"regime", "reason", "state_hash"});  // text, even if it reads as a number
  }
#if QS_WITH_GL
  if (renderer && sink && !r.interrupted && std::isnan(s.render_color_lo) &&
      (s.render_color_by == "speed" || s.render_color_by == "vy")) {
    // auto colour range: now that the kinematics are known, redraw every frame with one range
    const H5mdReader rd(h5);
    const auto range = run_color_range(s.render_color_by, s.render_color_lo, s.render_color_hi, rd.samples());
    RenderOptions ro;
    ro.width = s.render_width;
    ro.height = s.render_height;
    ro.color_by = s.render_color_by;
    ro.camera = s.render_camera;
    ro.zoom = s.render_zoom;
    ro.chain_threshold = s.render_chain_threshold;
    ro.chain_force = s.render_chain_force;
    ro.range_min = range[0];
    ro.range_max = range[1];
    const auto t0 = Clock::now();
    const std::int64_t nf = render_frames(rd, ro, s.render_gl, (fs::path(outdir) / "frames").string(), 0,
                                          rd.counts().frames - 1, 1, 0, nullptr);
    say("redrew " + std::to_string(nf) + " frames with one colour range for the run, " + s.render_color_by + " " +
        full(range[0]) + " .. " + full(range[1]) + " m/s (render.color_range = auto), in " + g4(seconds_since(t0)) +
        " s");
  }
#endif
  if (renderer && !r.interrupted) {
    // the run's kinematics plot, and an MP4 of the frames if ffmpeg is installed
    const std::string plot = (fs::path(outdir) / "kinematics.png").string();
    fs::remove(plot);
    cmd_plot({h5}, plot, s.render_gl, 1600, 700);
    if (s.render_mp4) {
      if (std::system("command -v ffmpeg > /dev/null 2>&1") == 0) {
        const std::string mp4 = (fs::path(outdir) / "run.mp4").string();
        const std::string cmd = "ffmpeg -y -loglevel error -framerate " + std::to_string(s.render_fps) + " -i '" +
                                (fs::path(outdir) / "frames" / "frame_%06d.png").string() +
                                "' -vf 'pad=ceil(iw/2)*2:ceil(ih/2)*2' -pix_fmt yuv420p -movflags +faststart '" + mp4 +
                                "'";
        say(std::system(cmd.c_str()) == 0 ? "wrote " + mp4 : "ffmpeg failed; no MP4 (the PNG frames are complete)");
      } else {
        say("no MP4: ffmpeg is not installed (apt-get install ffmpeg); the PNG frames are in " +
            (fs::path(outdir) / "frames").string());
      }
    }
  }
  std::printf("%s after %.4f s simulated, %lld steps, %.1f s wall (%.3g particle-steps/s); state hash %s\n",
              r.interrupted ? "interrupted" : "done", r.time, static_cast<long long>(r.steps), r.wall_seconds,
              n * (r.steps - step0) / std::max(r.wall_seconds, 1e-9), hash_hex(r.state_hash).c_str());
  std::printf(
      "regime: %s; Z_max = %.2f mm (%.2f d_i), peak speed %.3f m/s%s\n  %s\n", regime_name(r.regime.regime),
      1e3 * r.regime.z_max, r.regime.z_max / s.intruder_d(), r.regime.v_peak,
      r.regime.regime == Regime::terminal_velocity ? (", v_t = " + g4(r.regime.v_terminal) + " m/s").c_str() : "",
      r.regime.reason.c_str());
  if (output)
    std::printf("output: %s (open %s in ParaView; `quicksand info %s`)\n", h5.c_str(),
                (fs::path(outdir) / "run.xdmf").string().c_str(), h5.c_str());
  print_stages(w, r.stages.total());
  return r.interrupted ? interrupted_exit_code() : 0;
}

int cmd_info(const FileOptions& o) {
  const H5mdReader rd(o.file);
  const RunMeta m = rd.meta();
  const auto c = rd.counts();
  std::printf("%s: quicksand %s, %zu particles (intruder id %u), box %.4g x %.4g m, dt %.4g s, seed %llu\n",
              o.file.c_str(), m.code_version.c_str(), m.n_particles, m.intruder_id, m.box_width, m.box_height, m.dt,
              static_cast<unsigned long long>(m.seed));
  const auto times = rd.frame_times();
  std::printf("frames %lld (t = %.4g .. %.4g s), kinematics samples %lld, contacts %lld\n",
              static_cast<long long>(c.frames), times.empty() ? 0.0 : times.front(), times.empty() ? 0.0 : times.back(),
              static_cast<long long>(c.samples), static_cast<long long>(c.contacts));
  for (const auto& [k, v] : m.parameters)
    if (k == "name" || k == "intruder.zeta" || k == "intruder.psi" || k == "bed.count" || k == "contact.law")
      std::printf("  %s = %s\n", k.c_str(), v.c_str());
  const auto res = rd.result();
  if (res.empty())
    std::printf("no result: the run did not finish (killed?); the file holds everything up to its last flush\n");
  for (const auto& [k, v] : res)
    if (k.rfind("stage_seconds.", 0) != 0) std::printf("  result %s = %s\n", k.c_str(), v.c_str());
  const auto samples = rd.samples();
  if (!samples.empty()) {
    double zmax = 0, vmax = 0;
    for (const auto& k : samples) {
      zmax = std::max(zmax, k.depth);
      vmax = std::max(vmax, k.velocity);
    }
    std::printf("kinematics: last t = %.4g s, depth %.3f mm, v %.4f m/s; max depth %.3f mm, max speed %.4f m/s\n",
                samples.back().time, 1e3 * samples.back().depth, samples.back().velocity, 1e3 * zmax, vmax);
  }
  return 0;
}

int cmd_render(const RenderCmdOptions& o) {
#if !QS_WITH_GL
  (void)o;
  no_gl("`quicksand render` draws pictures; rebuild with GL (-DQS_WITH_GL=ON, the default)");
#else
  namespace fs = std::filesystem;
  install_signal_handlers();
  const H5mdReader rd(o.file);
  const RunMeta m = rd.meta();
  const auto c = rd.counts();
  const std::string outdir = o.outdir.empty() ? (fs::path(o.file).parent_path() / "frames").string() : o.outdir;
  if (fs::exists(outdir) && !o.overwrite && !fs::is_empty(outdir))
    throw ParameterError("output folder " + outdir +
                         " exists and is not empty; refusing to overwrite (give --overwrite)");
  const std::int64_t last = o.last < 0 ? c.frames - 1 : std::min(o.last, c.frames - 1);
  if (o.first < 0 || o.every < 1) throw ParameterError("--first must be >= 0 and --every >= 1");
  RenderOptions ro;
  ro.width = o.width;
  ro.height = o.height;
  ro.color_by = o.color_by;
  ro.camera = o.camera;
  ro.zoom = o.zoom;
  ro.chain_threshold = o.chain_threshold;
  ro.chain_force = o.chain_force;
  ro.force_chains = !o.no_chains;
  ro.overlays = !o.no_overlays;
  const auto given = color_range_from_text(o.color_range);
  const auto range = run_color_range(o.color_by, given[0], given[1], rd.samples());
  ro.range_min = range[0];
  ro.range_max = range[1];
  check_render_options(ro);  // before the output folder is made
  fs::create_directories(outdir);
  const auto t0 = Clock::now();
  std::string backend;
  bool interrupted = false;
  const std::int64_t n = render_frames(rd, ro, o.gl, outdir, o.first, last, o.every, 0, &backend, &interrupted);
  const double wall = seconds_since(t0);
  std::printf("rendered %lld frames of %s into %s (%s, %dx%d): %.3g frames/s\n", static_cast<long long>(n),
              o.file.c_str(), outdir.c_str(), backend.c_str(), o.width, o.height, n / std::max(wall, 1e-9));
  if (interrupted) {
    std::printf("interrupted by %s: frames 0 .. %lld are written\n", signal_name().c_str(),
                static_cast<long long>(n) - 1);
    return interrupted_exit_code();
  }
  return 0;
#endif
}

int cmd_export(const FileOptions& o) {
  install_signal_handlers();
  if (o.format != "lammps-dump" && o.format != "lammps-data" && o.format != "mdanalysis")
    throw ParameterError("--format '" + o.format + "' is not supported; allowed: lammps-dump, lammps-data, mdanalysis");
  if (o.frame != -1 && o.format != "lammps-data") throw ParameterError("--frame is for --format lammps-data only");
  std::string prefix = o.out;
  if (prefix.empty()) {
    prefix = o.file;
    if (prefix.size() > 3 && prefix.substr(prefix.size() - 3) == ".h5") prefix.resize(prefix.size() - 3);
  }
  if (o.format == "lammps-data") {
    const std::int64_t k = export_lammps_data(o.file, prefix + ".data", o.frame);
    std::printf("wrote %s.data (frame %lld; LAMMPS: units si, dimension 2, atom_style sphere)\n", prefix.c_str(),
                static_cast<long long>(k));
  } else if (o.format == "mdanalysis") {
    export_mdanalysis(o.file, prefix + ".h5md");
    std::printf("wrote %s.h5md (H5MD for MDAnalysis: 3D with z = 0, nm, ps)\n", prefix.c_str());
  } else {
    export_lammps_dump(o.file, prefix);
    std::printf("wrote %s.dump and %s.contacts.dump\n", prefix.c_str(), prefix.c_str());
  }
  return 0;
}

int cmd_bench(const BenchOptions& o) {
  if (o.tile < 1) throw ParameterError("--tile = " + std::to_string(o.tile) + " is out of range; allowed: >= 1");
  if (o.steps < 1) throw ParameterError("--steps must be >= 1");
  if (o.repeat < 1) throw ParameterError("--repeat must be >= 1");
  if (!(o.rho_p > 0)) throw ParameterError("--rho-p must be > 0 (kg/m^3)");
  const LammpsData data = read_lammps_data(o.bed);
  const double W0 = data.xhi - data.xlo, W = W0 * o.tile;

  // the benchmark scene (../shared/bench/README.md): bed, intruder, walls, Hertz-Mindlin e = 0.5
  WorldSpec<2> spec;
  spec.materials = {Material{"bed", 3.37e9, 0.15, o.rho_p, 0.5, 0.5, 0.0},
                    Material{"intruder", 210e9, 0.3, 4900.0, 0.5, 0.5, 0.0}};
  for (int t = 0; t < o.tile; ++t)
    for (const LammpsAtom& a : data.atoms) {
      ParticleSpec<2> ps;
      ps.x = {a.x - data.xlo + t * W0, a.y - data.ylo};
      ps.radius = 0.5 * a.diameter;
      ps.material = 0;
      spec.particles.push_back(ps);
    }
  if (!o.write_data.empty()) write_lammps_data(o.write_data, spec.particles, W, data.yhi - data.ylo, o.rho_p);

  // intruder touching the free surface above x = W/2
  const double Ri = 0.005, xc = 0.5 * W;
  double y0 = 0;
  for (const auto& ps : spec.particles) {
    const double reach = Ri + ps.radius, dx = ps.x[0] - xc;
    if (std::abs(dx) < reach) y0 = std::max(y0, ps.x[1] + std::sqrt(reach * reach - dx * dx));
  }
  ParticleSpec<2> intr;
  intr.x = {xc, y0};
  intr.radius = Ri;
  intr.material = 1;
  spec.particles.push_back(intr);
  spec.walls = box_walls(W, 0.0, 0);
  spec.config.normal = o.law == "linear" ? NormalLaw::linear : NormalLaw::hertz;
  spec.config.rolling = o.rolling;
  spec.config.skin = 1e-3;
  spec.config.dt.mode = TimeStepMode::fixed;
  const double G = 3.37e9 / (2 * 1.15);
  spec.config.dt.value = 0.2 * std::numbers::pi * 0.0025 * std::sqrt(49.0 / G) / (0.1631 * 0.15 + 0.8766);
  spec.config.dt.allow_unstable = true;  // the bench step is LAMMPS' (0.2 t_R at R = 2.5 mm), above our 0.2 t_R(r_min)

  // the thread counts to measure, each in turn within a repeat (alternating, so drift on a
  // shared machine spreads over all of them)
  std::vector<int> counts;
  if (o.threads.empty()) {
    counts = {hardware_threads()};
  } else {
    std::stringstream ss(o.threads);
    std::string item;
    while (std::getline(ss, item, ',')) {
      char* end = nullptr;
      const long t = std::strtol(item.c_str(), &end, 10);
      if (item.empty() || *end != '\0' || t < 1 || t > 1024)
        throw ParameterError("--threads '" + o.threads + "': '" + item +
                             "' is not a thread count; allowed: a comma-separated list of integers 1 .. 1024");
      counts.push_back(static_cast<int>(t));
    }
  }
  const std::size_t n = spec.particles.size();
  std::printf("bench: %zu particles (%s x %d, W = %.3f m), dt = %.5g s, %lld steps, %s%s, %s, threads %s, %d repeats\n",
              n, o.bed.c_str(), o.tile, W, spec.config.dt.value, static_cast<long long>(o.steps), o.law.c_str(),
              o.rolling ? "+rolling" : "", o.single ? "float" : "double", o.threads.empty() ? "all" : o.threads.c_str(),
              o.repeat);
  std::vector<std::vector<double>> rates(counts.size());
  auto one = [&](auto tag, int r, std::size_t c) {
    using Real = decltype(tag);
    spec.config.threads = counts[c];
    World<2, Real> world(spec);
    const auto t0 = Clock::now();
    world.run(o.steps);
    const double wall = seconds_since(t0);
    const double rate = n * static_cast<double>(o.steps) / wall;
    rates[c].push_back(rate);
    const auto& p = world.particles();
    const std::size_t ii = world.slot_of(static_cast<std::uint32_t>(n - 1));
    std::printf(
        "run %d threads=%d: %.3f s, particle_steps_per_s=%.4g; neighbour builds %lld, pairs %zu, contacts %zu, "
        "intruder depth %.6g mm, state bytes/particle %.0f\n",
        r + 1, counts[c], wall, rate, static_cast<long long>(world.neighbour_builds()), world.neighbour_pairs(),
        world.contact_count(), 1e3 * (y0 - p.x[1][ii]), static_cast<double>(world.memory_bytes()) / n);
    if (r == o.repeat - 1) print_stages(world, wall);
  };
  for (int r = 0; r < o.repeat; ++r)
    for (std::size_t c = 0; c < counts.size(); ++c) {
      if (o.single)
        one(float{}, r, c);
      else
        one(double{}, r, c);
    }
  double base = 0;
  for (std::size_t c = 0; c < counts.size(); ++c) {
    auto& v = rates[c];
    std::sort(v.begin(), v.end());
    const double med = v[v.size() / 2];
    if (c == 0) base = med;
    std::printf(
        "quicksand threads=%d particles=%zu steps=%lld %s median particle_steps_per_s=%.4g (min %.4g, max %.4g) "
        "speedup_vs_threads_%d=%.3f\n",
        counts[c], n, static_cast<long long>(o.steps), o.single ? "float" : "double", med, v.front(), v.back(),
        counts[0], med / base);
  }
  std::printf("peak_memory_MiB=%.1f\n", peak_rss_bytes() / 1048576.0);
  return 0;
}

}  // namespace qs
