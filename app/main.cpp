// quicksand: a heavy sphere sinking into a granular bed, by DEM. Command-line entry point.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "app/cmd_util.h"
#include "app/commands.h"
#include "app/compare_cmd.h"
#include "app/faults.h"
#include "app/figures_cmd.h"
#include "app/fit_cmd.h"
#include "app/lammps_engine.h"
#include "app/model_cmd.h"
#include "app/plot_cmd.h"
#include "app/sweep.h"
#include "app/trade_cmd.h"
#include "render/gl_build.h"
#include "render/imgdiff.h"
#include "sim/core.h"

namespace {

// One grammar: a flag means the same in every command that has it.
//   -o,--output   where the command writes (a file, a prefix or a folder)
//   --overwrite   replace what is there (without it, existing output is refused)
//   -s,--set      KEY=VALUE, repeatable (scene keys; model keys for model and fit)
//   --gl          the off-screen GL backend, osmesa | egl
CLI::Option* add_output(CLI::App* c, std::string& v, const std::string& what) {
  return c->add_option("-o,--output", v, what);
}
CLI::Option* add_overwrite(CLI::App* c, bool& v, const std::string& what) {
  return c->add_flag("--overwrite", v, what);
}
CLI::Option* add_sets(CLI::App* c, std::vector<std::string>& v, const std::string& what) {
  return c->add_option("-s,--set", v, what)
      ->type_name("KEY=VALUE")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
}
CLI::Option* add_gl(CLI::App* c, std::string& v, const std::string& what = "off-screen GL backend: osmesa | egl") {
  return c->add_option("--gl", v, what)->check(CLI::IsMember({"osmesa", "egl"}));
}

bool is_command(const CLI::App& app, const std::string& word) {
  for (const CLI::App* c : app.get_subcommands([](const CLI::App*) { return true; }))
    if (c->get_name() == word) return true;
  return false;
}
std::string unknown_command(const CLI::App& app, const std::string& word) {
  std::string best;
  std::size_t bd = 1000;
  for (const CLI::App* c : app.get_subcommands([](const CLI::App*) { return true; })) {
    const std::string& n = c->get_name();
    std::size_t d = qs::edit_distance(word, n);
    if (n.rfind(word, 0) == 0) d = std::min<std::size_t>(d, 1);  // a prefix: "exp" -> "export"
    if (d < bd) bd = d, best = n;
  }
  return "unknown command '" + word + "'" + (bd <= 2 ? "; did you mean '" + best + "'?" : "") +
         " (`quicksand --help` lists the commands)";
}

// one line per message: HDF5's descriptions may hold newlines
std::string one_line(const char* what) {
  std::string s = what;
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}
}  // namespace

// Exit codes (docs/faults.md): 0 done, 1 imgdiff "differ", 2 bad input (nothing run or written),
// 3 numerical failure, 4 I/O failure, 130 / 143 interrupted by SIGINT / SIGTERM.
int main(int argc, char** argv) {
  // Stepping threads (OpenMP, libgomp): by default a thread waiting at the end of a loop spins
  // for about 300,000 rounds; on a machine whose cores are shared with other work that spinning
  // takes the CPU the other stepping thread needs, and 2 threads ran 17x slower than 1 (measured,
  // docs/speed.md). libgomp reads its wait policy when it loads, before main, so it is set here
  // once and the program started again; a policy the user set is kept.
  if (!std::getenv("OMP_WAIT_POLICY") && !std::getenv("GOMP_SPINCOUNT")) {
    setenv("OMP_WAIT_POLICY", "passive", 1);
    execv("/proc/self/exe", argv);  // if that fails, go on with libgomp's defaults
  }
  qs::quiet_hdf5();  // HDF5 failures become one-line errors; no error stacks, no atexit report
  CLI::App app{"quicksand: a heavy sphere (the intruder) released onto a granular bed, simulated by DEM"};
  app.name("quicksand");
  app.require_subcommand(1);
  app.set_version_flag("--version", qs::version_text());

  qs::RunOptions run;
  auto* run_cmd =
      app.add_subcommand("run", "run an experiment: prepare (or reuse) the bed, release the intruder, write HDF5");
  run_cmd->add_option("scene", run.scene, "scene file (TOML); default: the built-in quick scene");
  add_sets(run_cmd, run.sets, "override a scene key (see `quicksand keys`); repeatable");
  add_output(run_cmd, run.outdir, "output folder (default out/<scene name>)");
  add_overwrite(run_cmd, run.overwrite, "replace an existing output folder");
  run_cmd->add_option("--resume", run.resume, "continue the run whose output folder this is, from its last checkpoint");
  run_cmd->add_flag("--again", run.again,
                    "with --resume: a finished run too, from its last checkpoint to its end again, its result "
                    "replaced (the end re-derived by this version's stop rules and classifier)");
  run_cmd->add_flag("--no-output", run.no_output, "write nothing (no HDF5 file, no checkpoints, no pictures)");
  add_gl(run_cmd, run.gl, "off-screen GL backend for the pictures: osmesa | egl (= --set render.gl=...)");
  run_cmd->add_option("--color-by", run.color_by, "speed | vy | contacts | layer | flat (= --set render.color_by=...)");
  run_cmd->add_option("--camera", run.camera, "bed | follow (= --set render.camera=...)");
  run_cmd->add_flag("-q,--quiet", run.quiet, "only the summary");
  run_cmd->add_option("--preset", run.preset,
                      "fast | balanced | accurate: the run's numerics (= --set preset=...; explicit keys win; "
                      "docs/trade.md)");
  run_cmd->add_option("--threads", run.threads, "stepping threads (= --set run.threads=N; 0 = all cores)")
      ->check(CLI::Range(0, 1024));
  run_cmd->add_flag("--force", run.force, "run even if the estimate is beyond a week of wall time");

  qs::RunOptions bed;
  auto* bed_cmd = app.add_subcommand("bed", "prepare (or reuse) the settled bed of a scene");
  bed_cmd->add_option("scene", bed.scene, "scene file (TOML); default: the built-in quick scene");
  add_sets(bed_cmd, bed.sets, "override a scene key (see `quicksand keys`); repeatable");
  bed_cmd->add_option("--threads", bed.threads, "stepping threads (= --set run.threads=N; 0 = all cores)")
      ->check(CLI::Range(0, 1024));
  bed_cmd->add_flag("--force", bed.force, "prepare even if the estimate is beyond a week of wall time");

  qs::FileOptions info;
  auto* info_cmd = app.add_subcommand("info", "summarise a result file");
  info_cmd->add_option("file", info.file, "run.h5, or the output folder holding it")->required();
  info_cmd->add_flag("--json", info.json,
                     "print one JSON object (numbers in SI units, null where a quantity does not apply)");

  qs::FileOptions exp;
  auto* export_cmd = app.add_subcommand("export", "export a result file for other tools");
  export_cmd->add_option("file", exp.file, "run.h5, or the output folder holding it")->required();
  export_cmd
      ->add_option("--format", exp.format,
                   "lammps-dump (<prefix>.dump + .contacts.dump, for OVITO and LAMMPS read_dump) | lammps-data "
                   "(<prefix>.data, one frame, for LAMMPS read_data) | mdanalysis (<prefix>.h5md: H5MD, 3D with z = 0, "
                   "nm, ps) | csv (<prefix>.csv: the intruder's kinematics, t, depth, velocity, acceleration, "
                   "resistance, with units in the header)")
      ->capture_default_str();
  export_cmd->add_option("--frame", exp.frame, "lammps-data: the frame to write (-1: the last)")->capture_default_str();
  add_output(export_cmd, exp.out, "output prefix (default: the file name without .h5)");
  add_overwrite(export_cmd, exp.overwrite, "replace existing output files");

  qs::BenchOptions bench;
  auto* bench_cmd =
      app.add_subcommand("bench", "step the benchmark bed with the intruder released; print particle-steps/s");
  bench_cmd->add_option("--bed", bench.bed,
                        "LAMMPS data file (atom_style sphere) holding a settled bed (default: the bundled "
                        "examples/beds/bed8k_settled.data)");
  bench_cmd->add_option("--tile", bench.tile, "side-by-side copies of the bed (3: 24,000 particles, 0.72 m)")
      ->capture_default_str();
  bench_cmd->add_option("--steps", bench.steps, "steps per repeat")->capture_default_str();
  bench_cmd->add_option("--repeat", bench.repeat, "repeats (the median is reported)")->capture_default_str();
  bench_cmd->add_option("--law", bench.law, "hertz | linear")
      ->check(CLI::IsMember({"hertz", "linear"}))
      ->capture_default_str();
  bench_cmd->add_flag("--rolling", bench.rolling, "add rolling resistance");
  bench_cmd->add_option("--bed.material.rho", bench.rho_p, "bed density, kg/m^3 (the scene key's name)")
      ->capture_default_str();
  bench_cmd->add_option("--rho-p", bench.rho_p, "deprecated: --bed.material.rho")->group("");
  bench_cmd->add_option("--write-data", bench.write_data, "also write the (tiled) bed as a LAMMPS data file");
  bench_cmd->add_option("--threads", bench.threads, "thread counts to measure, e.g. 1,2 (default: all cores)");
  bench_cmd->add_flag("--float", bench.single,
                      "step in single precision (World<2, float>), to measure the speed lever");
  bench_cmd->add_flag("--frozen", bench.frozen, "the frozen far field on (awake within 4 d_i of the intruder)");
  bench_cmd
      ->add_option("--friction", bench.friction,
                   "every material's friction (0: the tangential pieces and the spin are skipped)")
      ->capture_default_str();
  bench_cmd->add_flag("--full-work", bench.full_work,
                      "with --friction 0: evaluate the zero tangential pieces anyway (to measure the saving)");

  qs::RenderCmdOptions rnd;
  auto* render_cmd =
      app.add_subcommand("render", "re-render the frames of a result file into a PNG sequence (no display needed)");
  render_cmd->add_option("file", rnd.file, "run.h5, or the output folder holding it")->required();
  add_output(render_cmd, rnd.outdir, "folder for frame_000000.png, ... (default: frames/ beside the file)");
  add_gl(render_cmd, rnd.gl)->capture_default_str();
  render_cmd->add_option("--width", rnd.width, "pixels")->capture_default_str();
  render_cmd->add_option("--height", rnd.height, "pixels")->capture_default_str();
  render_cmd->add_option("--color-by", rnd.color_by, "speed | vy | contacts | layer | flat")->capture_default_str();
  render_cmd->add_option("--camera", rnd.camera, "bed | follow")->capture_default_str();
  render_cmd->add_option("--zoom", rnd.zoom, "follow camera: the view spans box width / zoom")->capture_default_str();
  render_cmd->add_option("--chain-threshold", rnd.chain_threshold, "draw contacts with |Fn|/F_ref at least this")
      ->capture_default_str();
  render_cmd
      ->add_option("--chain-force", rnd.chain_force,
                   "fixed chain force scale F_ref, N: |Fn|/F_ref comparable across frames (0: <Fn> per frame)")
      ->capture_default_str();
  render_cmd
      ->add_option("--color-range", rnd.color_range,
                   "lo,hi in the field's unit, or auto (speed 0 .. the intruder's peak speed, vy -peak .. peak, "
                   "from the file's kinematics; the other fields per frame)")
      ->capture_default_str();
  render_cmd->add_flag("--no-chains", rnd.no_chains, "no force chains");
  render_cmd->add_flag("--no-overlays", rnd.no_overlays, "no time stamp, scale bar, colour bar");
  add_overwrite(render_cmd, rnd.overwrite, "write into a non-empty output folder");
  render_cmd->add_option("--first", rnd.first, "first frame")->capture_default_str();
  render_cmd->add_option("--last", rnd.last, "last frame (-1: the last one)")->capture_default_str();
  render_cmd->add_option("--every", rnd.every, "every n-th frame")->capture_default_str();
  render_cmd->add_option("--chain-scale", rnd.chain_scale, "mean | fixed (--chain-force) | lithostatic")
      ->capture_default_str();
  render_cmd
      ->add_option("--mp4", rnd.mp4_file,
                   "also encode the frames into an MP4 with ffmpeg (default file: movie.mp4 in the output folder)")
      ->expected(0, 1);
  render_cmd->add_option("--fps", rnd.fps, "frame rate of the MP4")->capture_default_str()->check(CLI::Range(1, 240));

  std::string diff_a, diff_b, diff_out;
  qs::DiffOptions diff_opts;
  auto* diff_cmd =
      app.add_subcommand("imgdiff", "compare two PNG images (exit 0 within tolerance, 1 not, 2 unreadable)");
  diff_cmd->add_option("a", diff_a, "first PNG")->required();
  diff_cmd->add_option("b", diff_b, "second PNG")->required();
  add_output(diff_cmd, diff_out, "write a diff image (PNG) highlighting where they differ (never an input)");
  diff_cmd->add_option("--out", diff_out, "deprecated: -o/--output")->group("");
  add_overwrite(diff_cmd, diff_opts.overwrite, "replace an existing diff image");
  diff_cmd->add_option("--threshold", diff_opts.threshold, "a pixel differs when a channel differs by more (0..255)")
      ->capture_default_str();
  diff_cmd->add_option("--tolerance", diff_opts.tolerance, "allowed fraction of differing pixels (0..1)")
      ->capture_default_str();

  qs::PlotCmdOptions plt;
  plt.out = "plot.png";
  auto* plot_cmd = app.add_subcommand(
      "plot", "plot depth and velocity vs time of one or more result files (PNG, or SVG / PDF by the extension)");
  plot_cmd->add_option("files", plt.files, "run.h5 files (one series each)")->required();
  add_output(plot_cmd, plt.out, "file to write: .png, .svg or .pdf")->capture_default_str();
  add_overwrite(plot_cmd, plt.overwrite, "replace an existing file");
  plot_cmd->add_option("--label", plt.labels,
                       "a series' label, one per file in order (default: what tells them apart)");
  plot_cmd->add_option("--depth-unit", plt.depth_unit, "mm | di (intruder diameters)")
      ->check(CLI::IsMember({"mm", "di"}))
      ->capture_default_str();
  add_gl(plot_cmd, plt.gl)->capture_default_str();
  plot_cmd->add_option("--width", plt.width, "pixels")->capture_default_str();
  plot_cmd->add_option("--height", plt.height, "pixels")->capture_default_str();

  qs::RunOptions keys;
  auto* keys_cmd =
      app.add_subcommand("keys", "list the scene keys with their values in a scene (default: the quick scene)");
  keys_cmd->add_option("scene", keys.scene, "scene file (TOML)");
  add_sets(keys_cmd, keys.sets, "override a scene key; repeatable");

  // the analytic penetration model (sim/model)
  qs::ModelCmdOptions mdl;
  std::string model_keys_help = "model parameter, key=value; repeatable. Keys:";
  for (const auto& [k, h] : qs::model_keys()) model_keys_help += "\n    " + k + ": " + h;
  auto* model_cmd = app.add_subcommand(
      "model", "the analytic penetration model: Z_max (Eq. 8, Eq. 10), psi_c, regime, v_t; or a sweep as CSV + plot");
  add_sets(model_cmd, mdl.sets, model_keys_help);
  model_cmd->add_option("--sweep", mdl.sweep, "sweep one key: key=lo:hi[:n] (n = 200 by default), e.g. psi=1:350");
  add_output(model_cmd, mdl.out, "sweep output prefix: PREFIX.csv and PREFIX.png (default model-sweep-KEY)");
  add_overwrite(model_cmd, mdl.overwrite, "replace existing sweep output");
  bool model_no_plot = false;
  model_cmd->add_flag("--no-plot", model_no_plot, "sweep: write the CSV only");
  add_gl(model_cmd, mdl.gl)->capture_default_str();

  qs::FitCmdOptions fit;
  auto* fit_cmd = app.add_subcommand("fit", "fit the model's C_D (and drag k) to result files; print it and plot it");
  fit_cmd->add_option("files", fit.files, "run.h5 files")->required();
  add_sets(fit_cmd, fit.sets, "model parameter not in the runs: eps, mu_w, K, g, slab; repeatable");
  add_output(fit_cmd, fit.out, "plot file (default fit.png)");
  add_overwrite(fit_cmd, fit.overwrite, "replace an existing plot file");
  bool fit_no_drag = false, fit_no_plot = false;
  fit_cmd->add_flag("--no-drag", fit_no_drag, "fit C_D alone to the curves (k = 0)");
  fit_cmd->add_flag("--no-plot", fit_no_plot, "print the fit only");
  add_gl(fit_cmd, fit.gl)->capture_default_str();

  qs::CompareOptions cmp;
  auto* cmp_cmd = app.add_subcommand("compare-experiments",
                                     "the model against the published experiments shipped in assets/experiments");
  cmp_cmd->add_option("--data", cmp.data, "folder of data sets (*.toml); default: the shipped ones");
  add_output(cmp_cmd, cmp.out, "plot file (default experiments.png)");
  add_overwrite(cmp_cmd, cmp.overwrite, "replace an existing plot file");
  bool cmp_no_plot = false;
  cmp_cmd->add_flag("--no-plot", cmp_no_plot, "print the table only");
  add_gl(cmp_cmd, cmp.gl)->capture_default_str();

  qs::SweepOptions swp;
  auto* sweep_cmd = app.add_subcommand(
      "sweep", "run a family of cases (the values of some scene keys) N at a time; resumable; DIR/sweep.csv");
  sweep_cmd->add_option("file", swp.file, "sweep file (TOML: base, [vary], [set]; see docs/sweeps.md)");
  add_output(sweep_cmd, swp.outdir,
             "sweep folder (default sweeps/<sweep file name>); never replaced: --resume continues it");
  sweep_cmd->add_option("--resume", swp.resume, "continue the sweep in this folder (its own sweep file)");
  sweep_cmd->add_option("-j,--jobs", swp.jobs, "cases at a time (default: cores / threads per case)");
  sweep_cmd->add_option("--threads", swp.threads,
                        "threads per case (default: SLURM_CPUS_PER_TASK, else cores / cases at a time)");
  sweep_cmd->add_option("--refine", swp.refine, "bisect this varied key between cases of different regimes");
  sweep_cmd->add_option("--refine-width", swp.refine_width, "relative width at which a boundary is located")
      ->capture_default_str();
  sweep_cmd->add_option("--refine-rounds", swp.refine_max_rounds, "bisection rounds at most")->capture_default_str();
  sweep_cmd->add_flag("--retry-failed", swp.retry_failed, "run failed cases again");
  sweep_cmd->add_flag("-q,--quiet", swp.quiet, "no progress lines");
  sweep_cmd->add_option("--case", swp.case_index, "run one case of the sweep in DIR (0-based; a SLURM array task)");
  sweep_cmd->add_flag("--collect", swp.collect, "rebuild DIR/sweep.csv from what has ended; name what is missing");
  sweep_cmd->add_flag("--slurm", swp.slurm, "write DIR/sweep.sbatch, a SLURM job array over the unfinished cases");
  sweep_cmd->add_flag("--submit", swp.submit, "with --slurm: also submit it with sbatch");
  sweep_cmd->add_option("--partition", swp.partition, "with --slurm: #SBATCH --partition");
  sweep_cmd->add_option("--time", swp.time_limit, "with --slurm: #SBATCH --time per task (e.g. 2:00:00)");
  sweep_cmd->add_option("--cpus-per-task", swp.cpus_per_task, "with --slurm: threads per case")->capture_default_str();
  sweep_cmd->add_option("--mem", swp.mem, "with --slurm: #SBATCH --mem per task (e.g. 2G)");
  sweep_cmd->add_option("--account", swp.account, "with --slurm: #SBATCH --account");

  qs::TradeOptions trd;
  auto* trade_cmd = app.add_subcommand(
      "trade", "the speed/accuracy trade: reference and lever cases (resumable sweeps), table and Pareto PNG");
  trade_cmd->add_option("scene", trd.scene, "base scene (TOML); default: the built-in quick scene");
  trade_cmd->add_option("-o,--output", trd.outdir, "study folder (default trade/<scene name>)");
  trade_cmd->add_flag("--quick", trd.quick, "the small study of the CI test: one case, four levers");
  trade_cmd->add_option("--only", trd.only, "run only these variants (and the reference); repeatable")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  trade_cmd->add_option("--members", trd.members,
                        "release positions per case (the ensemble; 1-9); default 3, 1 with --quick");
  trade_cmd->add_option("--member-spacing", trd.member_spacing,
                        "m between release positions (0, -s, +s, -2s, ...); default 2 bed diameters");
  trade_cmd->add_option("-j,--jobs", trd.jobs, "cases at a time")->capture_default_str();
  trade_cmd->add_option("--threads", trd.threads,
                        "threads per case (default: SLURM_CPUS_PER_TASK, else cores / cases at a time)");
  trade_cmd->add_flag("--retry-failed", trd.retry_failed, "run failed cases again");
  trade_cmd->add_flag("--no-plot", trd.no_plot, "the table only (no GL needed)");
  trade_cmd->add_flag("-q,--quiet", trd.quiet, "no progress lines");

  qs::FiguresOptions figs;
  auto* figures_cmd = app.add_subcommand(
      "figures", "the paper's figures from a sweep folder: Fig. 2 family, Z_max/d_i vs psi with the model, regime map");
  figures_cmd->add_option("dirs", figs.dirs, "sweep folders (each holding sweep.csv), drawn together")->required();
  add_output(figures_cmd, figs.outdir, "folder for the PNGs (default DIR/figures)");
  add_overwrite(figures_cmd, figs.overwrite, "replace existing figures");
  add_gl(figures_cmd, figs.gl)->capture_default_str();
  figures_cmd->add_option("--width", figs.width, "pixels")->capture_default_str();
  figures_cmd->add_option("--height", figs.height, "pixels")->capture_default_str();

  qs::ExportSceneOptions xs;
  auto* xs_cmd = app.add_subcommand(
      "export-scene", "write a LAMMPS input deck and data file of a scene (its settled bed and the released intruder)");
  xs_cmd->add_option("scene", xs.scene, "scene file (TOML); default: the built-in quick scene");
  add_sets(xs_cmd, xs.sets, "override a scene key; repeatable");
  xs_cmd->add_option("--format", xs.format, "lammps")->capture_default_str();
  add_output(xs_cmd, xs.outdir, "folder to write (in.quicksand.lmp, bed.data, ...)")->required();
  add_overwrite(xs_cmd, xs.overwrite, "write into an existing folder");

  qs::ImportLammpsOptions im;
  auto* im_cmd = app.add_subcommand("import-lammps", "read the dumps of an exported deck's LAMMPS run into run.h5");
  im_cmd->add_option("dump", im.dump, "particles.dump (beside it: scene.toml, export.txt, intruder.txt)")->required();
  im_cmd->add_option("contacts", im.contacts, "contacts.dump (force chains); optional");
  add_output(im_cmd, im.out, "H5MD file to write")->required();
  add_overwrite(im_cmd, im.overwrite, "replace an existing file");

  if (argc < 2 || std::string(argv[1]) == "help") {  // no arguments: the help
    std::cout << app.help();
    return 0;
  }
  if (argv[1][0] != '-' && !is_command(app, argv[1])) {
    std::fprintf(stderr, "quicksand: error: %s\n", unknown_command(app, argv[1]).c_str());
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    std::fprintf(stderr, "quicksand: error: %s (see `quicksand%s --help`)\n", e.what(),
                 app.get_subcommands().empty() ? "" : (" " + app.get_subcommands().front()->get_name()).c_str());
    return 2;
  }
  mdl.plot = !model_no_plot;
  fit.drag = !fit_no_drag;
  fit.plot = !fit_no_plot;
  cmp.plot = !cmp_no_plot;
  try {
    if (*run_cmd) return qs::cmd_run(run);
    if (*bed_cmd) return qs::cmd_bed(bed);
    if (*info_cmd) return qs::cmd_info(info);
    if (*export_cmd) return qs::cmd_export(exp);
    if (*bench_cmd) return qs::cmd_bench(bench);
    if (*keys_cmd) return qs::cmd_keys(keys);
    if (*render_cmd) {
      rnd.mp4 = render_cmd->count("--mp4") > 0;
      return qs::cmd_render(rnd);
    }
    if (*plot_cmd) return qs::cmd_plot(plt);
    if (*model_cmd) return qs::cmd_model(mdl);
    if (*fit_cmd) return qs::cmd_fit(fit);
    if (*cmp_cmd) return qs::cmd_compare_experiments(cmp);
    if (*sweep_cmd) return qs::cmd_sweep(swp);
    if (*figures_cmd) return qs::cmd_figures(figs);
    if (*trade_cmd) return qs::cmd_trade(trd);
    if (*xs_cmd) return qs::cmd_export_scene(xs);
    if (*im_cmd) return qs::cmd_import_lammps(im);
    if (*diff_cmd) return qs::imgdiff_main(diff_a, diff_b, diff_out, diff_opts, std::cout);
  } catch (const qs::Interrupted& e) {
    std::fprintf(stderr, "quicksand: %s; everything written so far is kept\n", e.what());
    return qs::interrupted_exit_code();
  } catch (const qs::IoError& e) {
    std::fprintf(stderr, "quicksand: I/O error: %s\n", one_line(e.what()).c_str());
    return 4;
  } catch (const std::filesystem::filesystem_error& e) {
    std::fprintf(stderr, "quicksand: I/O error: %s: %s\n", e.path1().string().c_str(), e.code().message().c_str());
    return 4;
  } catch (const qs::ParameterError& e) {
    std::fprintf(stderr, "quicksand: error: %s\n", e.what());
    return 2;
  } catch (const qs::GlError& e) {
    std::fprintf(stderr, "quicksand: %s\n", e.what());
    return 2;
  } catch (const qs::NumericalFailure& e) {
    std::fprintf(stderr, "quicksand: numerical failure: %s\n", e.what());
    return 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "quicksand: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
