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

#include "app/faults.h"
#include "app/h5md.h"
#include "app/scene.h"
#include "app/sweep.h"
#include "app/sweep_folder.h"
#include "sim/core.h"
#include "sim/regime.h"

namespace qs {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::atomic<int> g_signal{0};
extern "C" void on_signal(int sig) { g_signal.store(sig); }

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
int regime_code(const std::string& name) {
  const auto r = parse_regime(name);
  if (!r) return -1;
  switch (*r) {
    case Regime::arrested:
      return 1;
    case Regime::accelerating:
      return 2;
    case Regime::terminal_velocity:
      return 3;
    case Regime::decelerating:
      return 4;
    case Regime::undetermined:
      break;
  }
  return -1;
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

class Sweep {
 public:
  Sweep(const SweepOptions& o) : o_(o) {}
  // the folder's lock goes with the sweep: a trade runs its variants' sweeps in one process, and
  // kept the reference's lock (an fd never closed) while the next variants ran, so a second trade
  // on the same study (other --only variants) was refused
  ~Sweep() {
    if (lock_fd_ >= 0) ::close(lock_fd_);
  }
  Sweep(const Sweep&) = delete;
  Sweep& operator=(const Sweep&) = delete;

  int main() {
    open();
    const Say say = [this](const std::string& m) { this->say(m); };
    if (o_.collect) return collect_sweep(f_, say);
    if (o_.slurm) return write_sbatch(f_, o_, say);
    if (o_.case_index >= 0) return run_one();
    int rc = run_cases(pending());
    if (rc == 0 && !o_.refine.empty()) rc = refine();
    write_summary(f_);
    const auto counts = tally();
    say("sweep " + f_.dir.string() + ": " + std::to_string(counts.first) + " of " + std::to_string(f_.cases.size()) +
        " cases finished, " + std::to_string(counts.second) + " failed" +
        (interrupted_alone_ > 0 ? ", " + std::to_string(interrupted_alone_) +
                                      " interrupted (`quicksand sweep --resume " + f_.dir.string() + "` resumes them)"
                                : std::string()) +
        "; summary in " + (f_.dir / "sweep.csv").string());
    if (rc != 0) return rc;
    return counts.second > 0 || interrupted_alone_ > 0 ? 1 : 0;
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
      f_.dir = o_.resume;
      if (!fs::is_regular_file(f_.dir / ".sweep" / "sweep.toml"))
        throw ParameterError("--resume " + f_.dir.string() + ": not a sweep folder (no .sweep/sweep.toml)");
      f_.file = (f_.dir / ".sweep" / "sweep.toml").string();
      text = read_text(f_.file);
      f_.spec = parse_sweep(text, f_.file);
      f_.spec.base_scene = read_text(f_.dir / ".sweep" / "base_path");
    } else {
      if (o_.file.empty()) throw ParameterError("sweep: give a sweep file, or --resume DIR");
      if (!fs::is_regular_file(o_.file)) throw ParameterError(o_.file + ": cannot open the sweep file");
      f_.file = o_.file;
      text = read_text(f_.file);
      f_.spec = parse_sweep(text, f_.file);
      f_.dir = o_.outdir.empty() ? fs::path("sweeps") / fs::path(f_.file).stem() : fs::path(o_.outdir);
    }
    if (!f_.spec.base_scene.empty() && f_.spec.base_scene.front() != '/')
      f_.spec.base_scene = fs::absolute(f_.spec.base_scene).lexically_normal().string();
    f_.cases = expand_sweep(f_.spec, &skipped_);  // every case validated before anything is written
    grid_n_ = f_.cases.size();
    if (!o_.refine.empty()) {
      const auto it = std::find_if(f_.spec.axes.begin(), f_.spec.axes.end(),
                                   [&](const SweepAxis& a) { return a.key == o_.refine; });
      if (it == f_.spec.axes.end()) throw ParameterError("--refine " + o_.refine + ": not a varied key of " + f_.file);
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
    if (o_.threads < 0)
      throw ParameterError("--threads must be >= 1 (0: SLURM_CPUS_PER_TASK, else cores / cases at a time)");
    if (o_.threads > 0 && o_.slurm)
      throw ParameterError("--threads " + std::to_string(o_.threads) +
                           " with --slurm: a SLURM task's threads are --cpus-per-task (SLURM_CPUS_PER_TASK)");
    if (o_.threads > 0 && (std::any_of(f_.spec.sets.begin(), f_.spec.sets.end(),
                                       [](const auto& kv) { return kv.first == "run.threads"; }) ||
                           std::any_of(f_.spec.axes.begin(), f_.spec.axes.end(),
                                       [](const SweepAxis& a) { return a.key == "run.threads"; })))
      throw ParameterError("--threads " + std::to_string(o_.threads) + ": " + f_.file +
                           " sets run.threads itself; drop one of the two");

    const fs::path rec = f_.dir / ".sweep";
    if (fs::exists(f_.dir) && !fs::exists(rec) && !fs::is_empty(f_.dir))
      throw ParameterError("output folder " + f_.dir.string() + " exists and is not a sweep folder; give another -o");
    if (fs::exists(rec / "sweep.toml")) {
      if (read_text(rec / "sweep.toml") != text)
        throw ParameterError(f_.dir.string() + " holds another sweep (its .sweep/sweep.toml differs from " + f_.file +
                             "); give another -o, or `sweep --resume " + f_.dir.string() + "`");
    }
    if ((o_.case_index >= 0 || o_.collect) && !fs::exists(rec / "sweep.toml"))
      throw ParameterError(f_.dir.string() +
                           ": not a sweep folder (no .sweep/sweep.toml); --case and --collect work "
                           "on an existing sweep");
    fs::create_directories(rec / "logs");
    // one sweep process runs a folder; array tasks (--case) lock their case instead, and --collect
    // only reads (its summary is written atomically, as every writer's is)
    const fs::path lock = o_.case_index >= 0 ? rec / ("case-" + std::to_string(o_.case_index) + ".lock") : rec / "lock";
    lock_fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (!o_.collect && (lock_fd_ < 0 || flock(lock_fd_, LOCK_EX | LOCK_NB) != 0))
      throw ParameterError(f_.dir.string() +
                           (o_.case_index >= 0 ? ": case " + std::to_string(o_.case_index) + " is being run already"
                                               : std::string(": another `quicksand sweep` is running on this folder")));
    if (!fs::exists(rec / "sweep.toml")) {
      write_text_file(rec / "sweep.toml", text);
      write_text_file(rec / "base_path", f_.spec.base_scene);
      if (!f_.spec.base_scene.empty()) write_text_file(rec / "base.toml", read_text(f_.spec.base_scene));
    } else if (!f_.spec.base_scene.empty() && fs::exists(rec / "base.toml") &&
               read_text(rec / "base.toml") != read_text(f_.spec.base_scene)) {
      throw ParameterError("the base scene " + f_.spec.base_scene + " changed since the sweep in " + f_.dir.string() +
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
      for (const auto& [k, v] : f_.spec.sets)
        if (k == "run.threads") threads = std::max(1, std::atoi(v.c_str())), set = true;
      for (const auto& a : f_.spec.axes) set |= a.key == "run.threads";
      if (!set) threads = std::max(1, cores / std::max(1, o_.jobs > 0 ? o_.jobs : cores));
      if (const char* c = std::getenv("SLURM_CPUS_PER_TASK"); !set && c && std::atoi(c) > 0) threads = std::atoi(c);
      if (!set && o_.threads > 0) threads = o_.threads;
      if (!set) threads_arg_ = "run.threads=" + std::to_string(threads);
    }
    jobs_ = o_.case_index >= 0 ? 1 : (o_.jobs > 0 ? o_.jobs : std::max(1, cores / threads));
    if (o_.case_index >= static_cast<int>(f_.cases.size()))
      throw ParameterError("--case " + std::to_string(o_.case_index) + ": the sweep in " + f_.dir.string() + " has " +
                           std::to_string(f_.cases.size()) + " cases (0 .. " + std::to_string(f_.cases.size() - 1) +
                           ")");
    if (o_.case_index >= 0 || o_.collect || o_.slurm) return;
    say("sweep " + f_.file + ": " + std::to_string(f_.cases.size()) + " cases" +
        (skipped_ ? " (" + std::to_string(skipped_) + " left out by [[skip]])" : std::string()) + " in " +
        f_.dir.string() + ", " + std::to_string(jobs_) + " at a time" +
        (has_threads_key ? ", " + std::to_string(threads) + (threads == 1 ? " thread each" : " threads each") : ""));
  }

  // Refinement cases added by earlier calls (.sweep/refined.tsv: name TAB key=value TAB ...).
  void load_refined() {
    std::ifstream in(f_.dir / ".sweep" / "refined.tsv");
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
      if (c.values.size() == f_.spec.axes.size() &&
          std::none_of(f_.cases.begin(), f_.cases.end(), [&](const SweepCase& x) { return x.name == c.name; }))
        f_.cases.push_back(std::move(c));
    }
  }
  void save_refined() {
    std::string text;
    for (std::size_t i = grid_size(); i < f_.cases.size(); ++i) {
      text += f_.cases[i].name;
      for (const auto& [k, v] : f_.cases[i].values) text += "\t" + k + "=" + v;
      text += "\n";
    }
    write_text_file(f_.dir / ".sweep" / "refined.tsv", text);
  }
  std::size_t grid_size() const { return grid_n_; }  // the product's cases, less the skipped ones

  // A failed case run again: its status goes, its attempts' wall time stays (the .partial file the
  // next end adds to), so the summary's wall_s counts every attempt.
  void retire_status(const SweepCase& c) {
    add_partial_wall(c, f_.status(c).wall);
    fs::remove(f_.status_path(c));
    fs::remove(f_.result_path(c));
  }

  // The case's earlier attempts' wall time (.sweep/<case>.partial; 0 when none), and adding to it.
  fs::path partial_path(const SweepCase& c) const { return f_.dir / ".sweep" / (c.name + ".partial"); }
  double partial_wall(const SweepCase& c) const {
    double before = 0;
    if (std::ifstream in(partial_path(c)); in) in >> before;
    return before;
  }
  void add_partial_wall(const SweepCase& c, double wall) {
    write_text_file(partial_path(c), fmt6(partial_wall(c) + wall) + "\n");
  }

  // The cases still to run, in order: not finished, and not failed unless --retry-failed.
  std::vector<std::size_t> pending() {
    std::vector<std::size_t> out;
    for (std::size_t i = 0; i < f_.cases.size(); ++i) {
      const CaseStatus s = f_.status((f_.cases[i]));
      if (s.present && s.exit == 0) continue;
      if (s.present && !o_.retry_failed) continue;
      if (s.present) retire_status(f_.cases[i]);
      out.push_back(i);
    }
    return out;
  }

  std::pair<int, int> tally() const {
    int done = 0, failed = 0;
    for (const auto& c : f_.cases) {
      const CaseStatus s = f_.status((c));
      if (s.present) (s.exit == 0 ? done : failed)++;
    }
    return {done, failed};
  }

  // ---- running ----
  pid_t start(const SweepCase& c) {
    const fs::path out = f_.dir / c.name;
    std::vector<std::string> args = {"quicksand", "run"};
    std::string how;
    if (fs::exists(out / "checkpoint.bin")) {
      args.push_back("--resume");
      args.push_back(out.string());
      how = "resuming";
    } else {
      if (!f_.spec.base_scene.empty()) args.push_back(f_.spec.base_scene);
      for (const auto& [k, v] : f_.spec.sets) args.insert(args.end(), {"--set", k + "=" + v});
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
    const int fd = ::open(f_.log_path(c).c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (fd < 0) throw std::runtime_error("cannot write " + f_.log_path(c).string());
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
        for (const auto& [pid, r] : running) {  // their wall time so far counts in the case's wall_s
          waitpid(pid, nullptr, 0);
          add_partial_wall(f_.cases[r.idx], std::chrono::duration<double>(Clock::now() - r.t0).count());
        }
        say("sweep interrupted (" + std::string(sig == SIGINT ? "SIGINT" : "SIGTERM") + "); " +
            std::to_string(running.size()) +
            " running cases were interrupted with it and resume from their "
            "checkpoints: `quicksand sweep --resume " +
            f_.dir.string() + "`");
        write_summary(f_);
        std::signal(SIGINT, SIG_DFL);
        std::signal(SIGTERM, SIG_DFL);
        return 128 + sig;
      }
      while (running.size() < static_cast<std::size_t>(jobs_) && next < todo.size()) {
        const std::size_t i = todo[next++];
        running[start(f_.cases[i])] = {i, Clock::now()};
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
      const SweepCase& c = f_.cases[it->second.idx];
      const double wall = std::chrono::duration<double>(Clock::now() - it->second.t0).count();
      running.erase(it);
      --left_total;
      const int code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      if (code == 130 || code == 143) {  // interrupted (it checkpoints there): resumes with the sweep's next --resume
        add_partial_wall(c, wall);
        // with the sweep, said once above; on its own (a signal to that run only), the case is not a
        // failure: it is left to resume, and the others go on
        if (g_signal.load() == 0) {
          ++interrupted_alone_;
          say("  " + c.name + ": interrupted on its own (exit " + std::to_string(code) + ") after " + duration(wall) +
              "; not a failure: it resumes from its checkpoint on the sweep's next --resume");
        }
        continue;
      }
      CaseStatus s;
      s.present = true;
      s.exit = code;
      s.wall = partial_wall(c) + wall;  // every attempt's wall time, interrupted ones included
      s.reason = code == 0 ? "finished" : failure_reason(f_.log_path(c), code);
      f_.write_status(c, s);
      fs::remove(partial_path(c));
      ++ended_here;
      wall_here += wall;
      say("  " + c.name + (code == 0 ? ": finished" : ": FAILED (" + s.reason + ")") + " in " + duration(wall));
      write_summary(f_);
      progress();
    }
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    return 0;
  }

  // ---- one case (a SLURM array task) ----
  int run_one() {
    const SweepCase& c = f_.cases[static_cast<std::size_t>(o_.case_index)];
    const CaseStatus s = f_.status((c));
    if (s.present && s.exit == 0) {
      say("case " + std::to_string(o_.case_index) + " (" + c.name + ") is finished; nothing to do");
      return 0;
    }
    if (s.present && !o_.retry_failed) {
      say("case " + std::to_string(o_.case_index) + " (" + c.name + ") failed before: " + s.reason +
          " (--retry-failed runs it again)");
      return 1;
    }
    if (s.present) retire_status(c);
    const int rc = run_cases({static_cast<std::size_t>(o_.case_index)});
    if (rc != 0) return rc;
    const CaseStatus e = f_.status((c));
    return e.present && e.exit == 0 ? 0 : 1;
  }

  // ---- --refine: bisect between neighbours of different regimes ----
  int refine() {
    std::size_t axis = 0;
    while (f_.spec.axes[axis].key != o_.refine) ++axis;
    for (int round = 0; round < o_.refine_max_rounds; ++round) {
      // group the finished cases by the values of the other keys
      std::map<std::vector<std::pair<std::string, std::string>>, std::vector<std::pair<double, int>>> groups;
      for (const auto& c : f_.cases) {
        const CaseStatus s = f_.status((c));
        if (!s.present || s.exit != 0) continue;
        const auto r = f_.result_of(c);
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
                          {o_.refine, exact_number(tidy(mid, lo, hi))});
          c.name = case_name(c.values);
          if (std::any_of(f_.cases.begin(), f_.cases.end(), [&](const SweepCase& x) { return x.name == c.name; }))
            continue;
          f_.cases.push_back(std::move(c));
          added.push_back(f_.cases.size() - 1);
        }
      }
      if (added.empty()) {
        say("refine " + o_.refine + ": every regime boundary is located to a relative width of " +
            fmt6(o_.refine_width) + " (or no neighbouring cases differ)");
        return 0;
      }
      save_refined();
      say("refine " + o_.refine + ", round " + std::to_string(round + 1) + ": " + std::to_string(added.size()) +
          " new cases");
      const int rc = run_cases(added);
      if (rc != 0) return rc;
    }
    say("refine " + o_.refine + ": stopped after " + std::to_string(o_.refine_max_rounds) +
        " rounds (--refine-rounds); some boundaries are wider than " + fmt6(o_.refine_width));
    return 0;
  }

  void say(const std::string& m) const {
    if (o_.quiet) return;
    std::printf("%s\n", m.c_str());
    std::fflush(stdout);
  }

  SweepOptions o_;
  SweepFolder f_;
  int interrupted_alone_ = 0;             // cases whose run was interrupted by a signal of its own (not the sweep's)
  std::size_t grid_n_ = 0, skipped_ = 0;  // cases of the product run / left out by [[skip]]
  std::string threads_arg_;
  int jobs_ = 1;
  int lock_fd_ = -1;
};

}  // namespace

int cmd_sweep(const SweepOptions& o) { return Sweep(o).main(); }

}  // namespace qs
