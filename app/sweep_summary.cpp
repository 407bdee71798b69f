// DIR/sweep.csv and `sweep DIR --collect` (see app/sweep_folder.h).
#include <cstdlib>

#include "app/faults.h"
#include "app/sweep_folder.h"

namespace qs {

namespace fs = std::filesystem;

namespace {

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

}  // namespace

void write_summary(const SweepFolder& f) {
  std::string out;
  for (const auto& a : f.spec.axes) out += csv_field(a.key) + ",";
  out +=
      "regime,z_max_m,z_max_over_d_i,v_peak_m_s,v_terminal_m_s,stop_time_s,steps,wall_s,exit,status,reason,"
      "run_file,case\n";
  for (const auto& c : f.cases) {
    for (const auto& [k, v] : c.values) out += csv_field(v) + ",";
    const CaseStatus s = f.status(c);
    std::map<std::string, std::string> r;
    if (s.present && s.exit == 0) {
      f.keep_result(c);  // a record missing (a case ended before records) or older than its run file
      r = f.result_of(c);
    }
    auto get = [&](const char* k) {
      const auto it = r.find(k);
      return it == r.end() ? std::string() : it->second;
    };
    std::string zd;
    if (!get("z_max").empty() && std::atof(get("d_i").c_str()) > 0)
      zd = fmt6(std::atof(get("z_max").c_str()) / std::atof(get("d_i").c_str()));
    const bool terminal = get("regime") == "terminal-velocity";
    const std::string status = !s.present ? (fs::exists(f.dir / c.name) ? "interrupted" : "not started")
                                          : (s.exit == 0 ? "finished" : "failed");
    out += csv_field(get("regime")) + "," + get("z_max") + "," + zd + "," + get("v_peak") + "," +
           (terminal ? get("v_terminal") : "") + "," + get("time") + "," + get("steps") + "," +
           (s.present ? fmt6(s.wall) : "") + "," + (s.present ? std::to_string(s.exit) : "") + "," + status + "," +
           csv_field(!get("error").empty() ? "result unreadable: " + get("error")
                     : s.present           ? s.reason
                                           : "") +
           "," + ((fs::exists(f.dir / c.name / "run.h5")) ? csv_field((fs::path(c.name) / "run.h5").string()) : "") +
           "," + csv_field(c.name) + "\n";
  }
  write_text_file(f.dir / "sweep.csv", out);
}

int collect_sweep(const SweepFolder& f, const Say& say) {
  write_summary(f);
  int missing = 0, failed = 0;
  for (std::size_t i = 0; i < f.cases.size(); ++i) {
    const CaseStatus s = f.status(f.cases[i]);
    if (s.present && s.exit == 0) continue;
    if (s.present) {
      ++failed;
      say("failed:  case " + std::to_string(i) + " " + f.cases[i].name + ": " + s.reason);
    } else {
      ++missing;
      say(std::string(fs::exists(f.dir / f.cases[i].name) ? "interrupted" : "missing") + ": case " + std::to_string(i) +
          " " + f.cases[i].name);
    }
  }
  say("collected " + f.dir.string() + ": " + std::to_string(f.cases.size() - missing - failed) + " of " +
      std::to_string(f.cases.size()) + " finished, " + std::to_string(failed) + " failed, " + std::to_string(missing) +
      " not finished; " + (f.dir / "sweep.csv").string());
  return missing + failed > 0 ? 1 : 0;
}

}  // namespace qs
