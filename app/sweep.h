#pragma once
// Sweeps: a family of ordinary runs over the values of some scene keys (`quicksand sweep`).
//
// Design note: a sweep file (TOML) names a base scene, the keys to vary (a list or a range of
// values each) and keys set for every case. Expansion is a pure function (the Cartesian product,
// in file order, the last key varying fastest, less the corners [[skip]] entries name); every case is validated as a
// scene before anything runs. Each case is an ordinary `quicksand run` in DIR/<case name>/, run as a child process (a
// crash of one case cannot take the sweep down, and each run keeps its own checkpoints, locks and
// exit codes). The sweep keeps its own records apart, in DIR/.sweep/: the sweep file and the base
// scene as given (so `sweep --resume DIR` needs nothing else), one status file per ended case
// (exit code, reason, wall time; written atomically after the child exits), and each case's log.
// What a case is, is decided from those records and the case folder alone: a status with exit 0
// is finished and never run again; one with another exit is failed and recorded (re-run only with
// --retry-failed); no status but a checkpoint in the case folder is interrupted and resumed with
// `run --resume`; nothing is started afresh. So re-running the same command continues where the
// sweep stopped, also after a restart of the machine. DIR/sweep.csv is rewritten (atomically)
// whenever a case ends. `--refine KEY` bisects KEY between neighbouring finished cases whose
// regimes differ (at equal values of the other keys) until each boundary is bracketed to a
// relative width; refine_points() is that rule as a pure function.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace qs {

/// One varied key and its values, as text for `--set key=value` (numbers printed to round-trip).
struct SweepAxis {
  std::string key;
  std::vector<std::string> values;
  int line = 0, column = 0;  // in the sweep file (axes are kept in file order)
};

/// One [[skip]] entry: a case is left out when, for every key of the entry, its value is one of
/// the listed ones (each key a varied key, each value one of its [vary] values).
struct SweepSkip {
  std::vector<std::pair<std::string, std::vector<std::string>>> keys;  // varied key -> values
  int line = 0;
};

struct SweepSpec {
  std::string source;      // the sweep file, for messages
  std::string base_scene;  // path of the base scene (relative paths resolved against the sweep file); "" = quick
  std::vector<SweepAxis> axes;
  std::vector<std::pair<std::string, std::string>> sets;  // key, value: set in every case
  std::vector<SweepSkip> skips;                           // corners of the product left out
};

struct SweepCase {
  std::string name;                                         // folder name, from the varied keys
  std::vector<std::pair<std::string, std::string>> values;  // varied key -> value
};

/// Parses a sweep file's text; throws ParameterError "SOURCE:LINE: ..." naming the key at fault.
/// Keys: base (string, optional), [vary] (key = [values] or {from, to, n, scale = "linear"|"log"}
/// or {from, to, step}), [set] (key = value), [[skip]] (key = value or [values], any number of
/// entries). Keys inside [vary]/[set]/[[skip]] are scene keys, dotted or as nested tables.
SweepSpec parse_sweep(const std::string& text, const std::string& source);

/// The cases of a spec, in order (the last axis varying fastest), with unique names, less those a
/// [[skip]] entry matches (their number in *skipped, if given). Every case is checked as a scene
/// (the base scene, the [set] keys, then its values); a bad key or value throws ParameterError
/// naming the sweep file, the line and the key.
std::vector<SweepCase> expand_sweep(const SweepSpec& spec, std::size_t* skipped = nullptr);

/// "psi=10_zeta=3.5": the varied keys' last components (the whole key, dots as '-', where two
/// share one) and values, safe as a folder name.
std::string case_name(const std::vector<std::pair<std::string, std::string>>& values);

/// The bisection rule of `--refine`: given the finished cases along one key (value, regime code;
/// any order, values > 0 for log midpoints), the next values to run: the midpoint (geometric if
/// both ends are > 0, else arithmetic) of every pair of neighbours whose regimes differ and whose
/// relative width (hi - lo) / lo exceeds `rel_width`. Empty when every boundary is known.
std::vector<double> refine_points(std::vector<std::pair<double, int>> known, double rel_width);

struct SweepOptions {
  std::string file;           // sweep file (or, with resume, empty)
  std::string outdir;         // DIR; default: sweeps/<sweep file name without extension>
  std::string resume;         // DIR of an existing sweep
  int jobs = 0;               // cases at a time; 0 = cores / threads per case
  int threads = 0;            // threads per case; 0 = SLURM_CPUS_PER_TASK, else cores / jobs
  std::string refine;         // key to bisect between regimes ("" = none)
  double refine_width = 0.1;  // relative width at which a boundary counts as located
  int refine_max_rounds = 8;  // bisection rounds at most
  bool retry_failed = false;
  bool quiet = false;
  // one case only (a SLURM array task): the index in the case list (grid, then refinement cases)
  int case_index = -1;
  bool collect = false;  // rebuild DIR/sweep.csv from what has ended, name what is missing; run nothing
  // SLURM: write DIR/sweep.sbatch (a job array over the unfinished cases) instead of running
  bool slurm = false, submit = false;
  std::string partition, time_limit, account, mem;
  int cpus_per_task = 1;
  std::vector<std::string> run_args;  // extra arguments for every `quicksand run` (tests: e.g. -q)
};

/// `quicksand sweep`: 0 when every case finished, 1 when some failed (or, with --collect, are
/// missing), 2 refused input, 130/143 interrupted (the running cases are interrupted too and resume
/// on the next call). With `slurm`, writes DIR/sweep.sbatch: one array task per unfinished case,
/// each `quicksand sweep DIR --case $SLURM_ARRAY_TASK_ID` with --requeue and SIGTERM 120 s before
/// the time limit (the case checkpoints and resumes when requeued or resubmitted).
int cmd_sweep(const SweepOptions& o);

}  // namespace qs
