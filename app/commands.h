#pragma once
// The quicksand sub-commands, callable from main() and from tests: their options and entry
// points. One file per command: run_cmd.cpp, bed_cmd.cpp, info_cmd.cpp, export_cmd.cpp,
// render_cmd.cpp (with the frame drawing `run` shares, app/render_cmd.h), bench_cmd.cpp,
// keys_cmd.cpp; what they share is in cmd_util.{h,cpp}. The other commands have their own headers
// (plot_cmd.h, model_cmd.h, sweep.h, figures_cmd.h, lammps_engine.h).

#include <cstdint>
#include <string>
#include <vector>

#include "render/render_options.h"

namespace qs {

struct RunOptions {
  std::string scene;              // scene file; empty = the built-in quick scene
  std::vector<std::string> sets;  // key=value assignments
  std::string outdir;             // empty = out/<scene name>
  std::string resume;             // output folder of a run to continue
  bool again = false;             // with resume: also a finished run, from its last checkpoint
  bool overwrite = false;         // replace an existing output folder
  bool no_output = false;         // no HDF5 file, no checkpoints
  std::string gl;                 // render.gl override (osmesa | egl)
  std::string color_by, camera;   // render.color_by, render.camera overrides ("" = as the scene says)
  int threads = -1;               // run.threads override (>= 0; -1 = as the scene says)
  std::string preset;             // = --set preset=...: fast | balanced | accurate (app/preset.h)
  bool quiet = false;
  bool force = false;  // run beyond a week of estimated wall time
};

struct FileOptions {
  std::string file;
  std::string format = "lammps-dump";
  std::string out;          // output prefix (export)
  bool overwrite = false;   // export: replace existing output files
  bool json = false;        // info: one JSON object instead of text
  std::int64_t frame = -1;  // lammps-data: the frame (negative: from the end)
};

struct BenchOptions {
  std::string bed;  // LAMMPS data file; "" = the bundled examples/beds/bed8k_settled.data (render/bundled.h)
  int tile = 1;     // side-by-side copies of the bed (3 gives the 24,000-particle, 0.72 m bed)
  std::int64_t steps = 3000;
  int repeat = 3;
  std::string law = "hertz";
  bool rolling = false;
  double rho_p = 49.0;     // bed density, kg/m^3
  std::string write_data;  // if set: write the (tiled) bed as a LAMMPS data file, for LAMMPS to step
  std::string threads;     // comma-separated thread counts to measure, e.g. "1,2"; empty = all cores
  bool single = false;     // step World<2, float> instead of World<2, double>
  bool frozen = false;     // the frozen far field (awake within 4 d_i of the intruder, 1e-4 m/s)
  double friction = 0.5;   // every material's Coulomb friction (0: the frictionless kernels)
  bool full_work = false;  // with friction 0: evaluate the (zero) tangential pieces anyway
};

struct RenderCmdOptions {
  std::string file;             // run.h5
  std::string outdir;           // default: <file's folder>/frames
  std::string gl = "osmesa";    // osmesa | egl
  int width = 0, height = 720;  // width 0: the bed's aspect (fitted_size)
  std::string color_by = "speed";
  std::string camera = "bed";
  double zoom = 4.0;
  double chain_threshold = kDefaultChainThreshold;
  double chain_force = 0.0;          // N; 0: chain ratios relative to each frame's <Fn>
  std::string chain_scale = "mean";  // mean | fixed | lithostatic (render.chain_scale)
  std::string color_range = "auto";  // "[lo, hi]" | "auto" (render.color_range)
  bool no_chains = false, no_overlays = false, overwrite = false;
  std::int64_t first = 0, last = -1, every = 1;  // frames to render
  bool mp4 = false;                              // also encode the frames into an MP4 (ffmpeg)
  std::string mp4_file;                          // default: <outdir>/movie.mp4
  int fps = 30;                                  // MP4 frame rate
};

/// The scene of `run`/`bed`: the file (or the built-in quick scene), the --set keys and --gl
/// applied, validated; `source` names it in messages, `text` is the file verbatim ("" if none).
/// With quasi2d, a 3D scene (bed.dimension = 3: LAMMPS' job, export-scene) is refused.
struct Scene;
Scene resolve_scene(const RunOptions& o, std::string& source, std::string& text, bool quasi2d = true);
/// The scene as TOML: every key set explicitly (so re-reading it gives the same scene).
std::string scene_toml(const Scene& s);

int cmd_run(const RunOptions& o);
int cmd_render(const RenderCmdOptions& o);
int cmd_bed(const RunOptions& o);
int cmd_info(const FileOptions& o);
int cmd_export(const FileOptions& o);
int cmd_bench(const BenchOptions& o);
/// Every scene key with its value in the given scene (o.scene, o.sets), or in the built-in quick scene.
int cmd_keys(const RunOptions& o);

/// "quicksand 0.2.0 (GL: ...)": the version and whether the pictures (GL) are compiled in.
std::string version_text();

/// Peak resident memory of this process (VmHWM), bytes; 0 if unknown.
std::int64_t peak_rss_bytes();

/// CPU time of this process so far, all threads, s (CLOCK_PROCESS_CPUTIME_ID).
double process_cpu_seconds();

}  // namespace qs
