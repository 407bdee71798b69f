// `quicksand info`: a summary of a result file (or of the run.h5 in an output folder), as text
// with units, or as one JSON object (--json) for scripts. A quantity that does not apply (the
// terminal velocity of a run that did not reach one) is "none" (null in JSON).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <regex>
#include <string>

#include "app/cmd_util.h"
#include "app/commands.h"
#include "app/h5md.h"
#include "sim/core.h"

namespace qs {

namespace {

// the unit of a /result key ("" if it has none)
std::string result_unit(const std::string& k) {
  static const std::map<std::string, std::string> units = {
      {"z_max", "m"},     {"v_peak", "m/s"}, {"v_terminal", "m/s"}, {"time", "s"},
      {"bed_depth", "m"}, {"dt", "s"},       {"wall_seconds", "s"}, {"particle_steps_per_s", "1/s"}};
  if (k.rfind("stage_seconds.", 0) == 0) return "s";
  const auto it = units.find(k);
  return it == units.end() ? "" : it->second;
}

// "%.*f" without a negative zero ("-0.0000" is "0.0000")
std::string fixed(double v, int digits) {
  char b[48];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  std::string s = b;
  if (s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

std::string plural(long long n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

std::string json_string(const std::string& s) {
  std::string o = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      o += '\\';
      o += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      o += b;
    } else {
      o += c;
    }
  }
  return o + "\"";
}

// JSON's number grammar (RFC 8259, section 6)
const std::regex& json_number_re() {
  static const std::regex re(R"(-?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)?)");
  return re;
}

// a stored value as JSON: a number or a boolean when it reads as one, else a string
std::string json_value(const std::string& v) {
  if (v == "true" || v == "false") return v;
  if (v == "none") return "null";
  return std::regex_match(v, json_number_re()) ? v : json_string(v);
}

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

}  // namespace

int cmd_info(const FileOptions& o) {
  const std::string file = run_file_of(o.file);  // an output folder: its run.h5
  const H5mdReader rd(file);
  const RunMeta m = rd.meta();
  const auto c = rd.counts();
  const auto times = rd.frame_times();
  auto res = rd.result();
  std::string regime;
  for (const auto& [k, v] : res)
    if (k == "regime") regime = v;
  for (auto& [k, v] : res)  // a terminal velocity only where the run reached one
    if (k == "v_terminal" && regime != "terminal-velocity") v = "none";
  const auto samples = rd.samples();
  double zmax = 0, vmax = 0;
  for (const auto& k : samples) {
    zmax = std::max(zmax, k.depth);
    vmax = std::max(vmax, k.velocity);
  }
  const char* shown[] = {"name", "intruder.zeta", "intruder.psi", "bed.count", "contact.law"};
  auto is_shown = [&](const std::string& k) {
    // which preset, and the numerics the run used
    return std::find(std::begin(shown), std::end(shown), k) != std::end(shown) || k == "preset" ||
           k.rfind("numerics.", 0) == 0;
  };

  if (o.json) {
    std::string j = "{\n";
    j += "  \"file\": " + json_string(file) + ",\n";
    j += "  \"code_version\": " + json_string(m.code_version) + ",\n";
    j += "  \"particles\": " + std::to_string(m.n_particles) + ",\n";
    j += "  \"intruder_id\": " + std::to_string(m.intruder_id) + ",\n";
    j += "  \"box_width_m\": " + json_number(m.box_width) + ",\n";
    j += "  \"box_height_m\": " + json_number(m.box_height) + ",\n";
    j += "  \"z_surface_m\": " + json_number(m.z_surface) + ",\n";
    j += "  \"dt_s\": " + json_number(m.dt) + ",\n";
    j += "  \"seed\": " + std::to_string(m.seed) + ",\n";
    j += "  \"frames\": " + std::to_string(c.frames) + ",\n";
    j += "  \"frame_time_first_s\": " + (times.empty() ? std::string("null") : json_number(times.front())) + ",\n";
    j += "  \"frame_time_last_s\": " + (times.empty() ? std::string("null") : json_number(times.back())) + ",\n";
    j += "  \"samples\": " + std::to_string(c.samples) + ",\n";
    j += "  \"contacts\": " + std::to_string(c.contacts) + ",\n";
    j += "  \"parameters\": {";
    bool first = true;
    for (const auto& [k, v] : m.parameters) {
      j += std::string(first ? "\n" : ",\n") + "    " + json_string(k) + ": " +
           (m.text_parameters.count(k) ? json_string(v) : json_value(v));
      first = false;
    }
    j += "\n  },\n  \"result\": ";
    if (res.empty()) {
      j += "null";
    } else {
      j += "{";
      first = true;
      for (const auto& [k, v] : res) {
        const bool text = k == "regime" || k == "reason" || k == "state_hash" || k == "outcome";
        j += std::string(first ? "\n" : ",\n") + "    " + json_string(k) + ": " +
             (text ? json_string(v) : json_value(v));
        first = false;
      }
      j += "\n  }";
    }
    j += ",\n  \"kinematics\": ";
    if (samples.empty()) {
      j += "null";
    } else {
      j += "{\"last_time_s\": " + json_number(samples.back().time) +
           ", \"last_depth_m\": " + json_number(samples.back().depth) +
           ", \"last_velocity_m_per_s\": " + json_number(samples.back().velocity) +
           ", \"max_depth_m\": " + json_number(zmax) + ", \"max_velocity_m_per_s\": " + json_number(vmax) + "}";
    }
    j += "\n}\n";
    std::fputs(j.c_str(), stdout);
    return 0;
  }

  std::printf("%s: quicksand %s, %s (intruder id %u), box %.4g x %.4g m, dt %.4g s, seed %llu\n", file.c_str(),
              m.code_version.c_str(), plural(static_cast<long long>(m.n_particles), "particle", "particles").c_str(),
              m.intruder_id, m.box_width, m.box_height, m.dt, static_cast<unsigned long long>(m.seed));
  const std::string span =
      times.empty() ? std::string("") : " (t = " + fixed(times.front(), 4) + " .. " + fixed(times.back(), 4) + " s)";
  std::printf("%s%s, %s, %s\n", plural(c.frames, "frame", "frames").c_str(), span.c_str(),
              plural(c.samples, "kinematics sample", "kinematics samples").c_str(),
              plural(c.contacts, "contact", "contacts").c_str());
  for (const auto& [k, v] : m.parameters)
    if (is_shown(k)) std::printf("  %s = %s\n", k.c_str(), v.c_str());
  if (res.empty())
    std::printf("no result: the run did not finish (killed?); the file holds everything up to its last flush\n");
  for (const auto& [k, v] : res) {
    if (k.rfind("stage_seconds.", 0) == 0) continue;
    const std::string u = v == "none" ? "" : result_unit(k);
    std::printf("  result %s = %s%s\n", k.c_str(), v.c_str(), u.empty() ? "" : (" " + u).c_str());
  }
  if (!samples.empty())
    std::printf("kinematics: last t = %s s, depth %s mm, v %s m/s; max depth %s mm, max speed %s m/s\n",
                fixed(samples.back().time, 4).c_str(), fixed(1e3 * samples.back().depth, 3).c_str(),
                fixed(samples.back().velocity, 4).c_str(), fixed(1e3 * zmax, 3).c_str(), fixed(vmax, 4).c_str());
  return 0;
}

}  // namespace qs
