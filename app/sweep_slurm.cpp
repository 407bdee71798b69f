// `quicksand sweep --slurm [--submit]`: a SLURM job array over a sweep's unfinished cases (see
// app/sweep.h). Each task is `quicksand sweep DIR --case $SLURM_ARRAY_TASK_ID`; the bed is
// prepared once by the bed cache's lock (app/bed_prep.h), so tasks never settle one bed twice.
#include <cstdio>
#include <stdexcept>

#include "app/faults.h"
#include "app/sweep_folder.h"
#include "sim/core.h"

namespace qs {

namespace fs = std::filesystem;

namespace {

// "0-3,5,7-9" from sorted indices
std::string array_ranges(const std::vector<std::size_t>& todo) {
  std::string array;
  for (std::size_t k = 0; k < todo.size();) {
    std::size_t e = k;
    while (e + 1 < todo.size() && todo[e + 1] == todo[e] + 1) ++e;
    if (!array.empty()) array += ',';
    array += std::to_string(todo[k]);
    if (e > k) array.append("-").append(std::to_string(todo[e]));
    k = e + 1;
  }
  return array;
}

}  // namespace

int write_sbatch(const SweepFolder& f, const SweepOptions& o, const Say& say) {
  if (o.cpus_per_task < 1) throw ParameterError("--cpus-per-task must be >= 1");
  for (const std::string* v : {&o.partition, &o.time_limit, &o.account, &o.mem})
    if (v->find_first_of(" \t\n'\"\\$`;") != std::string::npos)
      throw ParameterError("SLURM option '" + *v + "': no spaces, quotes or shell characters");
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < f.cases.size(); ++i) {
    const CaseStatus s = f.status(f.cases[i]);
    if (!(s.present && (s.exit == 0 || !o.retry_failed))) todo.push_back(i);
  }
  write_summary(f);
  if (todo.empty()) {
    say("every case of " + f.dir.string() + " has ended; nothing to submit (`quicksand sweep " + f.dir.string() +
        " --collect`)");
    return 0;
  }
  const fs::path abs_dir = fs::absolute(f.dir).lexically_normal();
  const std::string exe = fs::read_symlink("/proc/self/exe").string();
  fs::create_directories(f.records() / "slurm");
  std::string t = "#!/bin/bash\n";
  t += "# quicksand sweep " + abs_dir.string() + ": one array task per unfinished case (" +
       std::to_string(todo.size()) + " of " + std::to_string(f.cases.size()) +
       "); written by `quicksand sweep --slurm`\n";
  t += "#SBATCH --job-name=quicksand-" + fs::path(abs_dir).filename().string() + "\n";
  t += "#SBATCH --array=" + array_ranges(todo) + "\n";
  t += "#SBATCH --cpus-per-task=" + std::to_string(o.cpus_per_task) + "\n";
  t += "#SBATCH --ntasks=1\n";
  t += "#SBATCH --output=" + (abs_dir / ".sweep" / "slurm" / "%A_%a.out").string() + "\n";
  t += "#SBATCH --requeue\n";
  t += "#SBATCH --signal=B:TERM@120\n";  // the case checkpoints and ends before the time limit
  if (!o.partition.empty()) t += "#SBATCH --partition=" + o.partition + "\n";
  if (!o.time_limit.empty()) t += "#SBATCH --time=" + o.time_limit + "\n";
  if (!o.account.empty()) t += "#SBATCH --account=" + o.account + "\n";
  if (!o.mem.empty()) t += "#SBATCH --mem=" + o.mem + "\n";
  t += "cd '" + fs::current_path().string() +
       "' || exit 1  # relative paths of the scene (bed cache) as at submission\n";
  t += "exec '" + exe + "' sweep '" + abs_dir.string() + "' --case \"$SLURM_ARRAY_TASK_ID\"" +
       (o.retry_failed ? " --retry-failed" : "") + "\n";
  const fs::path script = f.dir / "sweep.sbatch";
  write_text_file(script, t);
  fs::permissions(script, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add);
  const std::string cmd = "sbatch --parsable '" + fs::absolute(script).string() + "'";
  if (!o.submit) {
    say("wrote " + script.string() + ": " + std::to_string(todo.size()) + " array tasks; submit with\n  " + cmd);
    return 0;
  }
  std::FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) throw std::runtime_error("cannot run sbatch");
  std::string outp;
  char buf[256];
  while (std::fgets(buf, sizeof buf, p)) outp += buf;
  const int st = pclose(p);
  while (!outp.empty() && (outp.back() == '\n' || outp.back() == ' ')) outp.pop_back();
  if (st != 0) throw std::runtime_error("sbatch failed: " + outp);
  say("submitted job array " + outp + " (" + std::to_string(todo.size()) + " tasks) from " + script.string() +
      "; collect with `quicksand sweep " + f.dir.string() + " --collect`");
  write_text_file(f.records() / "slurm" / "last_job", outp + "\n");
  return 0;
}

}  // namespace qs
