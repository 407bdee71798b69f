// `quicksand sweep`: runs the cases of a sweep file as child `quicksand run` processes, N at a
// time, records how each ended, resumes what was interrupted, bisects regime boundaries, and keeps
// DIR/sweep.csv current. See app/sweep.h for the design.
#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "app/h5md.h"
#include "app/scene.h"
#include "app/sweep.h"
#include "sim/core.h"

namespace qs {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::atomic<int> g_signal{0};
extern "C" void on_signal(int sig) { g_signal.store(sig); }

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Writes `text` to `p` atomically (a temporary file in the same folder, then rename).
void write_atomic(const fs::path& p, const std::string& text) {
  const fs::path tmp = p.string() + ".tmp" + std::to_string(getpid());  // concurrent writers (array tasks)
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    out.flush();
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, p);
}

// The record of one ended case (DIR/.sweep/<name>.status): "exit = N", "reason = ...", "wall = s".
struct Status {
  bool present = false;
  int exit = -1;
  std::string reason;
  double wall = 0;
};

Status read_status(const fs::path& p) {
  Status s;
  std::ifstream in(p);
  if (!in) return s;
  std::string line;
  bool have_exit = false;
  while (std::getline(in, line)) {
    const auto eq = line.find(" = ");
    if (eq == std::string::npos) continue;
    const std::string k = line.substr(0, eq), v = line.substr(eq + 3);
    try {
      if (k == "exit") s.exit = std::stoi(v), have_exit = true;
      if (k == "wall") s.wall = std::stod(v);
    } catch (const std::exception&) {
      have_exit = false;
    }
    if (k == "reason") s.reason = v;
  }
  s.present = have_exit;  // a damaged record counts as absent: the case is looked at again
  return s;
}

// The last line of a log that carries a quicksand error, for a failed case's reason.
std::string failure_reason(const fs::path& log, int code) {
  std::ifstream in(log);
  std::string line, last;
  while (std::getline(in, line))
    if (line.rfind("quicksand:", 0) == 0) last = line;
  if (last.empty()) return "exit " + std::to_string(code) + " (see " + log.string() + ")";
  return last;
}

// The regime codes --refine compares; -1 for runs whose regime says nothing about a boundary.
int regime_code(const std::string& r) {
  if (r == "arrested") return 1;
  if (r == "accelerating") return 2;
  if (r == "terminal-velocity") return 3;
  return -1;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string fmt(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

std::string duration(double s) {
  char b[64];
  if (s < 90)
    std::snprintf(b, sizeof b, "%.0f s", s);
  else if (s < 5400)
    std::snprintf(b, sizeof b, "%.0f min", s / 60);
  else
    std::snprintf(b, sizeof b, "%.1f h", s / 3600);
  return b;
}

// Rounds a bisection midpoint to 4 significant digits where that keeps it strictly inside
// (lo, hi), for readable case names.
double tidy(double mid, double lo, double hi) {
  char b[64];
  std::snprintf(b, sizeof b, "%.4g", mid);
  const double r = std::strtod(b, nullptr);
  return (r > lo && r < hi) ? r : mid;
}

std::string shortest(double v) {
  char b[64];
  for (int p = 1; p <= 17; ++p) {
    std::snprintf(b, sizeof b, "%.*g", p, v);
    if (std::strtod(b, nullptr) == v) break;
  }
  return b;
}

class Sweep {
 public:
  Sweep(const SweepOptions& o) : o_(o) {}

  int main() {
    open();
    if (o_.collect) return collect();
    if (o_.slurm) return write_sbatch();
    if (o_.case_index >= 0) return run_one();
    int rc = run_cases(pending());
    if (rc == 0 && !o_.refine.empty()) rc = refine();
    write_summary();
    const auto counts = tally();
    say("sweep " + dir_.string() + ": " + std::to_string(counts.first) + " of " + std::to_string(cases_.size()) +
        " cases finished, " + std::to_string(counts.second) + " failed; summary in " + (dir_ / "sweep.csv").string());
    if (rc != 0) return rc;
    return counts.second > 0 ? 1 : 0;
  }

 private:
  // ---- set-up: the sweep folder, its records and its lock ----
  void open() {
    std::string text;
    if (o_.resume.empty() && !o_.file.empty() && fs::is_directory(o_.file)) {  // `sweep DIR` continues DIR
      o_.resume = o_.file;
      o_.file.clear();
    }
    if (!o_.resume.empty()) {
      if (!o_.file.empty()) throw ParameterError("sweep --resume DIR takes no sweep file (DIR holds its own)");
      dir_ = o_.resume;
      if (!fs::is_regular_file(dir_ / ".sweep" / "sweep.toml"))
        throw ParameterError("--resume " + dir_.string() + ": not a sweep folder (no .sweep/sweep.toml)");
      file_ = (dir_ / ".sweep" / "sweep.toml").string();
      text = read_file(file_);
      spec_ = parse_sweep(text, file_);
      spec_.base_scene = read_file(dir_ / ".sweep" / "base_path");
    } else {
      if (o_.file.empty()) throw ParameterError("sweep: give a sweep file, or --resume DIR");
      if (!fs::is_regular_file(o_.file)) throw ParameterError(o_.file + ": cannot open the sweep file");
      file_ = o_.file;
      text = read_file(file_);
      spec_ = parse_sweep(text, file_);
      dir_ = o_.outdir.empty() ? fs::path("sweeps") / fs::path(file_).stem() : fs::path(o_.outdir);
    }
    if (!spec_.base_scene.empty() && spec_.base_scene.front() != '/')
      spec_.base_scene = fs::absolute(spec_.base_scene).lexically_normal().string();
    cases_ = expand_sweep(spec_);  // every case validated before anything is written
    if (!o_.refine.empty()) {
      const auto it =
          std::find_if(spec_.axes.begin(), spec_.axes.end(), [&](const SweepAxis& a) { return a.key == o_.refine; });
      if (it == spec_.axes.end()) throw ParameterError("--refine " + o_.refine + ": not a varied key of " + file_);
      for (const auto& v : it->values) {
        char* end = nullptr;
        std::strtod(v.c_str(), &end);
        if (end == v.c_str() || *end)
          throw ParameterError("--refine " + o_.refine + ": value '" + v + "' is no number");
      }
      if (!(o_.refine_width > 0 && o_.refine_width < 10))
        throw ParameterError("--refine-width must be > 0 and < 10 (a relative width)");
    }
    if (o_.jobs < 0) throw ParameterError("-j must be >= 1 (0: as many as cores / threads per case)");

    const fs::path rec = dir_ / ".sweep";
    if (fs::exists(dir_) && !fs::exists(rec) && !fs::is_empty(dir_))
      throw ParameterError("output folder " + dir_.string() + " exists and is not a sweep folder; give another -o");
    if (fs::exists(rec / "sweep.toml")) {
      if (read_file(rec / "sweep.toml") != text)
        throw ParameterError(dir_.string() + " holds another sweep (its .sweep/sweep.toml differs from " + file_ +
                             "); give another -o, or `sweep --resume " + dir_.string() + "`");
    }
    if ((o_.case_index >= 0 || o_.collect) && !fs::exists(rec / "sweep.toml"))
      throw ParameterError(dir_.string() +
                           ": not a sweep folder (no .sweep/sweep.toml); --case and --collect work "
                           "on an existing sweep");
    fs::create_directories(rec / "logs");
    // one sweep process runs a folder; array tasks (--case) lock their case instead, and --collect
    // only reads (its summary is written atomically, as every writer's is)
    const fs::path lock = o_.case_index >= 0 ? rec / ("case-" + std::to_string(o_.case_index) + ".lock") : rec / "lock";
    lock_fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (!o_.collect && (lock_fd_ < 0 || flock(lock_fd_, LOCK_EX | LOCK_NB) != 0))
      throw ParameterError(dir_.string() +
                           (o_.case_index >= 0 ? ": case " + std::to_string(o_.case_index) + " is being run already"
                                               : std::string(": another `quicksand sweep` is running on this folder")));
    if (!fs::exists(rec / "sweep.toml")) {
      write_atomic(rec / "sweep.toml", text);
      write_atomic(rec / "base_path", spec_.base_scene);
      if (!spec_.base_scene.empty()) write_atomic(rec / "base.toml", read_file(spec_.base_scene));
    } else if (!spec_.base_scene.empty() && fs::exists(rec / "base.toml") &&
               read_file(rec / "base.toml") != read_file(spec_.base_scene)) {
      throw ParameterError("the base scene " + spec_.base_scene + " changed since the sweep in " + dir_.string() +
                           " started (its copy: .sweep/base.toml); restore it or start a new sweep");
    }
    load_refined();

    // threads per case and cases at a time
    const int cores = std::max(1u, std::thread::hardware_concurrency());
    bool has_threads_key = false;
    for (const SceneKey& k : scene_keys()) has_threads_key |= k.key == "run.threads";
    int threads = 1;
    if (has_threads_key) {
      bool set = false;
      for (const auto& [k, v] : spec_.sets)
        if (k == "run.threads") threads = std::max(1, std::atoi(v.c_str())), set = true;
      for (const auto& a : spec_.axes) set |= a.key == "run.threads";
      if (!set) threads = std::max(1, cores / std::max(1, o_.jobs > 0 ? o_.jobs : cores));
      if (const char* c = std::getenv("SLURM_CPUS_PER_TASK"); !set && c && std::atoi(c) > 0) threads = std::atoi(c);
      if (!set) threads_arg_ = "run.threads=" + std::to_string(threads);
    }
    jobs_ = o_.case_index >= 0 ? 1 : (o_.jobs > 0 ? o_.jobs : std::max(1, cores / threads));
    if (o_.case_index >= static_cast<int>(cases_.size()))
      throw ParameterError("--case " + std::to_string(o_.case_index) + ": the sweep in " + dir_.string() + " has " +
                           std::to_string(cases_.size()) + " cases (0 .. " + std::to_string(cases_.size() - 1) + ")");
    if (o_.case_index >= 0 || o_.collect || o_.slurm) return;
    say("sweep " + file_ + ": " + std::to_string(cases_.size()) + " cases in " + dir_.string() + ", " +
        std::to_string(jobs_) + " at a time" +
        (has_threads_key ? ", " + std::to_string(threads) + " threads each" : ""));
  }

  // Refinement cases added by earlier calls (.sweep/refined.tsv: name TAB key=value TAB ...).
  void load_refined() {
    std::ifstream in(dir_ / ".sweep" / "refined.tsv");
    std::string line;
    while (std::getline(in, line)) {
      std::stringstream ss(line);
      std::string field;
      SweepCase c;
      std::getline(ss, c.name, '\t');
      while (std::getline(ss, field, '\t')) {
        const auto eq = field.find('=');
        if (eq != std::string::npos) c.values.emplace_back(field.substr(0, eq), field.substr(eq + 1));
      }
      if (c.values.size() == spec_.axes.size() &&
          std::none_of(cases_.begin(), cases_.end(), [&](const SweepCase& x) { return x.name == c.name; }))
        cases_.push_back(std::move(c));
    }
  }
  void save_refined() {
    std::string text;
    for (std::size_t i = grid_size(); i < cases_.size(); ++i) {
      text += cases_[i].name;
      for (const auto& [k, v] : cases_[i].values) text += "\t" + k + "=" + v;
      text += "\n";
    }
    write_atomic(dir_ / ".sweep" / "refined.tsv", text);
  }
  std::size_t grid_size() const {
    std::size_t n = 1;
    for (const auto& a : spec_.axes) n *= a.values.size();
    return n;
  }

  fs::path status_path(const SweepCase& c) const { return dir_ / ".sweep" / (c.name + ".status"); }
  fs::path log_path(const SweepCase& c) const { return dir_ / ".sweep" / "logs" / (c.name + ".log"); }

  // The cases still to run, in order: not finished, and not failed unless --retry-failed.
  std::vector<std::size_t> pending() {
    std::vector<std::size_t> out;
    for (std::size_t i = 0; i < cases_.size(); ++i) {
      const Status s = read_status(status_path(cases_[i]));
      if (s.present && s.exit == 0) continue;
      if (s.present && !o_.retry_failed) continue;
      if (s.present) fs::remove(status_path(cases_[i]));
      out.push_back(i);
    }
    return out;
  }

  std::pair<int, int> tally() const {
    int done = 0, failed = 0;
    for (const auto& c : cases_) {
      const Status s = read_status(status_path(c));
      if (s.present) (s.exit == 0 ? done : failed)++;
    }
    return {done, failed};
  }

  // ---- running ----
  pid_t start(const SweepCase& c) {
    const fs::path out = dir_ / c.name;
    std::vector<std::string> args = {"quicksand", "run"};
    std::string how;
    if (fs::exists(out / "checkpoint.bin")) {
      args.push_back("--resume");
      args.push_back(out.string());
      how = "resuming";
    } else {
      if (!spec_.base_scene.empty()) args.push_back(spec_.base_scene);
      for (const auto& [k, v] : spec_.sets) args.insert(args.end(), {"--set", k + "=" + v});
      for (const auto& [k, v] : c.values) args.insert(args.end(), {"--set", k + "=" + v});
      if (!threads_arg_.empty()) args.insert(args.end(), {"--set", threads_arg_});
      args.insert(args.end(), {"-o", out.string()});
      if (fs::exists(out)) args.push_back("--overwrite");  // started before, but no checkpoint yet
      how = fs::exists(out) ? "restarting" : "starting";
    }
    for (const auto& a : o_.run_args) args.push_back(a);
    std::string line = "== sweep: " + how + " case " + c.name + ":";
    for (const auto& a : args) line += " " + a;
    line += "\n";
    const int fd = ::open(log_path(c).c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (fd < 0) throw std::runtime_error("cannot write " + log_path(c).string());
    if (::write(fd, line.data(), line.size()) < 0) { /* the log line is informative only */
    }
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    std::fflush(nullptr);
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("fork failed");
    if (pid == 0) {
      setpgid(0, 0);  // the sweep forwards signals itself; a terminal's Ctrl-C reaches only the sweep
      std::signal(SIGINT, SIG_DFL);
      std::signal(SIGTERM, SIG_DFL);
      dup2(fd, 1);
      dup2(fd, 2);
      execv("/proc/self/exe", argv.data());
      _exit(127);
    }
    ::close(fd);
    say("  " + how + " " + c.name);
    return pid;
  }

  // Runs the given cases, jobs_ at a time; returns 0, or 128 + the signal that interrupted it.
  int run_cases(const std::vector<std::size_t>& todo) {
    struct Running {
      std::size_t idx;
      Clock::time_point t0;
    };
    std::map<pid_t, Running> running;
    std::size_t next = 0;
    int left_total = static_cast<int>(todo.size());
    int ended_here = 0;
    double wall_here = 0;
    auto last_progress = Clock::now();
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    const auto t_start = Clock::now();
    auto progress = [&]() {
      const auto [done, failed] = tally();
      const int left = left_total - static_cast<int>(running.size());
      std::string eta = "unknown";
      if (ended_here > 0)
        eta = duration((left + 0.5 * static_cast<double>(running.size())) * (wall_here / ended_here) / jobs_);
      say("sweep: " + std::to_string(done) + " done, " + std::to_string(failed) + " failed, " +
          std::to_string(running.size()) + " running, " + std::to_string(left) + " left; " +
          duration(std::chrono::duration<double>(Clock::now() - t_start).count()) + " elapsed, ETA " + eta);
      last_progress = Clock::now();
    };
    while (next < todo.size() || !running.empty()) {
      const int sig = g_signal.load();
      if (sig != 0) {
        for (const auto& [pid, r] : running) kill(pid, sig);
        for (const auto& [pid, r] : running) waitpid(pid, nullptr, 0);
        say("sweep interrupted (" + std::string(sig == SIGINT ? "SIGINT" : "SIGTERM") + "); " +
            std::to_string(running.size()) +
            " running cases were interrupted with it and resume from their "
            "checkpoints: `quicksand sweep --resume " +
            dir_.string() + "`");
        write_summary();
        std::signal(SIGINT, SIG_DFL);
        std::signal(SIGTERM, SIG_DFL);
        return 128 + sig;
      }
      while (running.size() < static_cast<std::size_t>(jobs_) && next < todo.size()) {
        const std::size_t i = todo[next++];
        running[start(cases_[i])] = {i, Clock::now()};
      }
      int st = 0;
      const pid_t pid = waitpid(-1, &st, WNOHANG);
      if (pid <= 0) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        if (Clock::now() - last_progress > std::chrono::seconds(30)) progress();
        continue;
      }
      const auto it = running.find(pid);
      if (it == running.end()) continue;
      const SweepCase& c = cases_[it->second.idx];
      const double wall = std::chrono::duration<double>(Clock::now() - it->second.t0).count();
      running.erase(it);
      --left_total;
      const int code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      const fs::path partial = dir_ / ".sweep" / (c.name + ".partial");
      double before = 0;
      if (std::ifstream in(partial); in) in >> before;
      if (g_signal.load() != 0 && (code == 130 || code == 143)) {  // interrupted with the sweep: resumes later
        write_atomic(partial, fmt(before + wall) + "\n");
        continue;
      }
      Status s;
      s.present = true;
      s.exit = code;
      s.wall = before + wall;  // every attempt's wall time, interrupted ones included
      s.reason = code == 0 ? "finished" : failure_reason(log_path(c), code);
      write_atomic(status_path(c),
                   "exit = " + std::to_string(s.exit) + "\nreason = " + s.reason + "\nwall = " + fmt(s.wall) + "\n");
      fs::remove(partial);
      ++ended_here;
      wall_here += wall;
      say("  " + c.name + (code == 0 ? ": finished" : ": FAILED (" + s.reason + ")") + " in " + duration(wall));
      write_summary();
      progress();
    }
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    return 0;
  }

  // ---- one case (a SLURM array task) ----
  int run_one() {
    const SweepCase& c = cases_[static_cast<std::size_t>(o_.case_index)];
    const Status s = read_status(status_path(c));
    if (s.present && s.exit == 0) {
      say("case " + std::to_string(o_.case_index) + " (" + c.name + ") is finished; nothing to do");
      return 0;
    }
    if (s.present && !o_.retry_failed) {
      say("case " + std::to_string(o_.case_index) + " (" + c.name + ") failed before: " + s.reason +
          " (--retry-failed runs it again)");
      return 1;
    }
    if (s.present) fs::remove(status_path(c));
    const int rc = run_cases({static_cast<std::size_t>(o_.case_index)});
    if (rc != 0) return rc;
    const Status e = read_status(status_path(c));
    return e.present && e.exit == 0 ? 0 : 1;
  }

  // ---- --collect: the summary from whatever has ended ----
  int collect() {
    write_summary();
    int missing = 0, failed = 0;
    for (std::size_t i = 0; i < cases_.size(); ++i) {
      const Status s = read_status(status_path(cases_[i]));
      if (s.present && s.exit == 0) continue;
      if (s.present) {
        ++failed;
        say("failed:  case " + std::to_string(i) + " " + cases_[i].name + ": " + s.reason);
      } else {
        ++missing;
        say(std::string(fs::exists(dir_ / cases_[i].name) ? "interrupted" : "missing") + ": case " + std::to_string(i) +
            " " + cases_[i].name);
      }
    }
    say("collected " + dir_.string() + ": " + std::to_string(cases_.size() - missing - failed) + " of " +
        std::to_string(cases_.size()) + " finished, " + std::to_string(failed) + " failed, " + std::to_string(missing) +
        " not finished; " + (dir_ / "sweep.csv").string());
    return missing + failed > 0 ? 1 : 0;
  }

  // ---- --slurm: a job array over the unfinished cases ----
  int write_sbatch() {
    if (o_.cpus_per_task < 1) throw ParameterError("--cpus-per-task must be >= 1");
    for (const std::string* v : {&o_.partition, &o_.time_limit, &o_.account, &o_.mem})
      if (v->find_first_of(" \t\n'\"\\$`;") != std::string::npos)
        throw ParameterError("SLURM option '" + *v + "': no spaces, quotes or shell characters");
    std::vector<std::size_t> todo;
    for (std::size_t i = 0; i < cases_.size(); ++i) {
      const Status s = read_status(status_path(cases_[i]));
      if (!(s.present && (s.exit == 0 || !o_.retry_failed))) todo.push_back(i);
    }
    write_summary();
    if (todo.empty()) {
      say("every case of " + dir_.string() + " has ended; nothing to submit (`quicksand sweep " + dir_.string() +
          " --collect`)");
      return 0;
    }
    std::string array;  // "0-3,5,7-9"
    for (std::size_t k = 0; k < todo.size();) {
      std::size_t e = k;
      while (e + 1 < todo.size() && todo[e + 1] == todo[e] + 1) ++e;
      array += (array.empty() ? "" : ",") + std::to_string(todo[k]) +
               (e > k ? "-" + std::to_string(todo[e]) : std::string());
      k = e + 1;
    }
    const fs::path abs_dir = fs::absolute(dir_).lexically_normal();
    const std::string exe = fs::read_symlink("/proc/self/exe").string();
    fs::create_directories(dir_ / ".sweep" / "slurm");
    std::string t = "#!/bin/bash\n";
    t += "# quicksand sweep " + abs_dir.string() + ": one array task per unfinished case (" +
         std::to_string(todo.size()) + " of " + std::to_string(cases_.size()) +
         "); written by `quicksand sweep --slurm`\n";
    t += "#SBATCH --job-name=quicksand-" + fs::path(abs_dir).filename().string() + "\n";
    t += "#SBATCH --array=" + array + "\n";
    t += "#SBATCH --cpus-per-task=" + std::to_string(o_.cpus_per_task) + "\n";
    t += "#SBATCH --ntasks=1\n";
    t += "#SBATCH --output=" + (abs_dir / ".sweep" / "slurm" / "%A_%a.out").string() + "\n";
    t += "#SBATCH --requeue\n";
    t += "#SBATCH --signal=B:TERM@120\n";  // the case checkpoints and ends before the time limit
    if (!o_.partition.empty()) t += "#SBATCH --partition=" + o_.partition + "\n";
    if (!o_.time_limit.empty()) t += "#SBATCH --time=" + o_.time_limit + "\n";
    if (!o_.account.empty()) t += "#SBATCH --account=" + o_.account + "\n";
    if (!o_.mem.empty()) t += "#SBATCH --mem=" + o_.mem + "\n";
    t += "cd '" + fs::current_path().string() +
         "' || exit 1  # relative paths of the scene (bed cache) as at submission\n";
    t += "exec '" + exe + "' sweep '" + abs_dir.string() + "' --case \"$SLURM_ARRAY_TASK_ID\"" +
         (o_.retry_failed ? " --retry-failed" : "") + "\n";
    const fs::path script = dir_ / "sweep.sbatch";
    write_atomic(script, t);
    fs::permissions(script, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add);
    const std::string cmd = "sbatch --parsable '" + fs::absolute(script).string() + "'";
    if (!o_.submit) {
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
        "; collect with `quicksand sweep " + dir_.string() + " --collect`");
    write_atomic(dir_ / ".sweep" / "slurm" / "last_job", outp + "\n");
    return 0;
  }

  // ---- reading results ----
  std::map<std::string, std::string> result_of(const SweepCase& c) const {
    std::map<std::string, std::string> out;
    const fs::path h5 = dir_ / c.name / "run.h5";
    if (!fs::exists(h5)) return out;
    try {
      const H5mdReader rd(h5.string());
      for (const auto& [k, v] : rd.result()) out[k] = v;
      const RunMeta m = rd.meta();
      const double d = std::atof(m.parameter("intruder.diameter").c_str());
      const double zeta = std::atof(m.parameter("intruder.zeta").c_str());
      const double dp = std::atof(m.parameter("bed.diameter").c_str());
      out["d_i"] = fmt(d > 0 ? d : zeta * dp);
    } catch (const std::exception& e) {
      out["error"] = e.what();
    }
    return out;
  }

  // ---- --refine: bisect between neighbours of different regimes ----
  int refine() {
    std::size_t axis = 0;
    while (spec_.axes[axis].key != o_.refine) ++axis;
    for (int round = 0; round < o_.refine_max_rounds; ++round) {
      // group the finished cases by the values of the other keys
      std::map<std::vector<std::pair<std::string, std::string>>, std::vector<std::pair<double, int>>> groups;
      for (const auto& c : cases_) {
        const Status s = read_status(status_path(c));
        if (!s.present || s.exit != 0) continue;
        const auto r = result_of(c);
        const auto reg = r.find("regime");
        if (reg == r.end() || regime_code(reg->second) < 0) continue;
        auto others = c.values;
        others.erase(others.begin() + static_cast<std::ptrdiff_t>(axis));
        groups[others].emplace_back(std::strtod(c.values[axis].second.c_str(), nullptr), regime_code(reg->second));
      }
      std::vector<std::size_t> added;
      for (const auto& [others, known] : groups) {
        auto sorted = known;
        std::sort(sorted.begin(), sorted.end());
        for (double mid : refine_points(known, o_.refine_width)) {
          // the neighbours it splits, for a tidy value
          double lo = -HUGE_VAL, hi = HUGE_VAL;
          for (const auto& [v, r] : sorted) {
            if (v < mid) lo = std::max(lo, v);
            if (v > mid) hi = std::min(hi, v);
          }
          SweepCase c;
          c.values = others;
          c.values.insert(c.values.begin() + static_cast<std::ptrdiff_t>(axis),
                          {o_.refine, shortest(tidy(mid, lo, hi))});
          c.name = case_name(c.values);
          if (std::any_of(cases_.begin(), cases_.end(), [&](const SweepCase& x) { return x.name == c.name; })) continue;
          cases_.push_back(std::move(c));
          added.push_back(cases_.size() - 1);
        }
      }
      if (added.empty()) {
        say("refine " + o_.refine + ": every regime boundary is located to a relative width of " +
            fmt(o_.refine_width) + " (or no neighbouring cases differ)");
        return 0;
      }
      save_refined();
      say("refine " + o_.refine + ", round " + std::to_string(round + 1) + ": " + std::to_string(added.size()) +
          " new cases");
      const int rc = run_cases(added);
      if (rc != 0) return rc;
    }
    say("refine " + o_.refine + ": stopped after " + std::to_string(o_.refine_max_rounds) +
        " rounds (--refine-rounds); some boundaries are wider than " + fmt(o_.refine_width));
    return 0;
  }

  // ---- DIR/sweep.csv ----
  void write_summary() const {
    std::string out;
    for (const auto& a : spec_.axes) out += csv_field(a.key) + ",";
    out +=
        "regime,z_max_m,z_max_over_d_i,v_peak_m_s,v_terminal_m_s,stop_time_s,steps,wall_s,exit,status,reason,"
        "run_file\n";
    for (const auto& c : cases_) {
      for (const auto& [k, v] : c.values) out += csv_field(v) + ",";
      const Status s = read_status(status_path(c));
      std::map<std::string, std::string> r;
      if (s.present && s.exit == 0) r = result_of(c);
      auto get = [&](const char* k) {
        const auto it = r.find(k);
        return it == r.end() ? std::string() : it->second;
      };
      std::string zd;
      if (!get("z_max").empty() && std::atof(get("d_i").c_str()) > 0)
        zd = fmt(std::atof(get("z_max").c_str()) / std::atof(get("d_i").c_str()));
      const bool terminal = get("regime") == "terminal-velocity";
      const std::string status = !s.present ? (fs::exists(dir_ / c.name) ? "interrupted" : "not started")
                                            : (s.exit == 0 ? "finished" : "failed");
      out += csv_field(get("regime")) + "," + get("z_max") + "," + zd + "," + get("v_peak") + "," +
             (terminal ? get("v_terminal") : "") + "," + get("time") + "," + get("steps") + "," +
             (s.present ? fmt(s.wall) : "") + "," + (s.present ? std::to_string(s.exit) : "") + "," + status + "," +
             csv_field(s.present ? s.reason : "") + "," +
             ((fs::exists(dir_ / c.name / "run.h5")) ? csv_field((fs::path(c.name) / "run.h5").string()) : "") + "\n";
    }
    write_atomic(dir_ / "sweep.csv", out);
  }

  void say(const std::string& m) const {
    if (o_.quiet) return;
    std::printf("%s\n", m.c_str());
    std::fflush(stdout);
  }

  SweepOptions o_;
  SweepSpec spec_;
  std::string file_;
  fs::path dir_;
  std::vector<SweepCase> cases_;
  std::string threads_arg_;
  int jobs_ = 1;
  int lock_fd_ = -1;
};

}  // namespace

int cmd_sweep(const SweepOptions& o) { return Sweep(o).main(); }

}  // namespace qs
