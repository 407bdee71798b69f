// The records of a sweep folder (see app/sweep_folder.h).
#include "app/sweep_folder.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "app/faults.h"
#include "app/fit_cmd.h"
#include "app/h5md.h"

namespace qs {

namespace fs = std::filesystem;

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::map<std::string, std::string> read_record(const fs::path& p, bool* opened) {
  std::map<std::string, std::string> out;
  std::ifstream in(p);
  if (opened) *opened = in.is_open();
  std::string line;
  while (std::getline(in, line))
    if (const auto eq = line.find(" = "); eq != std::string::npos) out[line.substr(0, eq)] = line.substr(eq + 3);
  return out;
}

std::string fmt6(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

CaseStatus SweepFolder::status(const SweepCase& c) const {
  // a status without a whole integer exit code (torn, or edited by hand) counts as absent: the case
  // runs again rather than being trusted; so does one whose wall time is not a finite number
  CaseStatus s;
  const auto f = read_record(status_path(c));
  const auto exit = f.find("exit");
  if (exit == f.end()) return s;
  const std::string& e = exit->second;
  int code = 0;
  const auto [end, err] = std::from_chars(e.data(), e.data() + e.size(), code);
  if (e.empty() || err != std::errc() || end != e.data() + e.size()) return s;
  if (const auto w = f.find("wall"); w != f.end()) {
    char* wend = nullptr;
    const double v = std::strtod(w->second.c_str(), &wend);
    if (w->second.empty() || !wend || *wend != '\0' || !std::isfinite(v)) return s;
    s.wall = v;
  }
  s.exit = code, s.present = true;
  if (const auto r = f.find("reason"); r != f.end()) s.reason = r->second;
  return s;
}

void SweepFolder::keep_result(const SweepCase& c) const {
  const fs::path h5 = dir / c.name / "run.h5", rec = result_path(c);
  std::error_code ec;
  if (!fs::exists(h5) || (fs::exists(rec) && fs::last_write_time(rec, ec) >= fs::last_write_time(h5, ec))) return;
  auto fields = result_of(c);
  if (fields.count("error")) return;  // nothing to keep of a run file that cannot be read
  try {  // what the figures need of it (fit_cmd.h); a run they cannot read keeps its result alone
    for (auto& [k, v] : record_fields(read_run_for_model(h5.string()))) fields[k] = v;
  } catch (const std::exception&) {
  }
  std::string text;
  for (auto [k, v] : fields) {
    for (char& ch : v)
      if (ch == '\n' || ch == '\r') ch = ' ';
    text += k + " = " + v + "\n";
  }
  write_text_file(rec, text);
}

void SweepFolder::write_status(const SweepCase& c, const CaseStatus& s) const {
  // a finished case's result is copied beside its status first, so the records alone carry the
  // summary (a folder kept without its run files, or restored from a copy of .sweep/, still has it);
  // a case that failed this time keeps no result of an earlier attempt
  if (s.exit == 0)
    keep_result(c);
  else
    fs::remove(result_path(c));
  write_text_file(status_path(c),
                  "exit = " + std::to_string(s.exit) + "\nreason = " + s.reason + "\nwall = " + fmt6(s.wall) + "\n");
}

std::map<std::string, std::string> SweepFolder::result_of(const SweepCase& c) const {
  std::map<std::string, std::string> out;
  const fs::path h5 = dir / c.name / "run.h5";
  if (!fs::exists(h5)) {
    // the run file is gone: the copy the sweep kept when the case ended (write_status), if any
    bool opened = false;
    out = read_record(result_path(c), &opened);
    if (!opened) {
      if (status(c).present)
        out["error"] = "no run file (" + h5.string() + ") and no record " + result_path(c).string();
    } else if (out.count("z_max") == 0 || out.count("d_i") == 0) {
      out.clear();
      out["error"] = result_path(c).string() + ": no z_max or d_i (a damaged record)";
    }
    return out;
  }
  try {
    const H5mdReader rd(h5.string());
    for (const auto& [k, v] : rd.result()) out[k] = v;
    const RunMeta m = rd.meta();
    const double d = std::atof(m.parameter("intruder.diameter").c_str());
    const double zeta = std::atof(m.parameter("intruder.zeta").c_str());
    const double dp = std::atof(m.parameter("bed.diameter").c_str());
    out["d_i"] = fmt6(d > 0 ? d : zeta * dp);
  } catch (const std::exception& e) {
    out["error"] = e.what();
  }
  return out;
}

}  // namespace qs
