// Sweep files: parsing, expansion into cases, case names, and the bisection rule of --refine.
#include <toml++/toml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "app/scene.h"
#include "app/sweep.h"
#include "sim/core.h"

namespace qs {
namespace {

[[noreturn]] void bad(const std::string& where, const std::string& what) { throw ParameterError(where + ": " + what); }

// Shortest text that reads back as the same double (std::to_chars without a precision).
std::string value_text(const toml::node& n, const std::string& where, const std::string& key) {
  if (auto v = n.as_integer()) return std::to_string(v->get());
  if (auto v = n.as_floating_point()) {
    if (!std::isfinite(v->get())) bad(where, "key '" + key + "': values must be finite numbers");
    return exact_number(v->get());
  }
  if (auto v = n.as_boolean()) return v->get() ? "true" : "false";
  if (auto v = n.as_string()) return v->get();
  bad(where, "key '" + key + "': a value must be a number, a boolean or a string");
}

double number_of(const toml::table& t, const char* field, const std::string& where, const std::string& key) {
  const toml::node* n = t.get(field);
  if (!n) bad(where, "key '" + key + "': a range needs '" + field + "'");
  if (auto v = n->as_integer()) return static_cast<double>(v->get());
  if (auto v = n->as_floating_point()) {
    if (!std::isfinite(v->get())) bad(where, "key '" + key + "': '" + field + "' must be finite");
    return v->get();
  }
  bad(where, "key '" + key + "': '" + field + "' must be a number");
}

// A range {from, to, n, scale} or {from, to, step}.
std::vector<std::string> range_values(const toml::table& t, const std::string& where, const std::string& key) {
  for (const auto& [name, node] : t) {
    const std::string f(name.str());
    if (f != "from" && f != "to" && f != "n" && f != "scale" && f != "step")
      bad(where, "key '" + key + "': unknown range field '" + f + "'; allowed: from, to, n, scale, step");
  }
  const double from = number_of(t, "from", where, key), to = number_of(t, "to", where, key);
  const bool ints = t.get("from")->is_integer() && t.get("to")->is_integer();
  std::vector<std::string> out;
  if (t.get("step")) {
    if (t.get("n") || t.get("scale")) bad(where, "key '" + key + "': give either step or n (with scale), not both");
    const double step = number_of(t, "step", where, key);
    if (!(step > 0)) bad(where, "key '" + key + "': step must be > 0");
    if (to < from) bad(where, "key '" + key + "': a range needs from <= to");
    const double count = std::floor((to - from) / step + 1e-9) + 1;
    if (count > 10000) bad(where, "key '" + key + "': more than 10,000 values");
    const bool int_step = ints && t.get("step")->is_integer();
    for (int k = 0; k < static_cast<int>(count); ++k) {
      const double v = from + k * step;
      out.push_back(int_step ? std::to_string(static_cast<std::int64_t>(std::llround(v))) : exact_number(v));
    }
    return out;
  }
  const toml::node* nn = t.get("n");
  if (!nn || !nn->is_integer()) bad(where, "key '" + key + "': a range needs an integer n (or a step)");
  const std::int64_t n = nn->as_integer()->get();
  if (n < 2 || n > 10000) bad(where, "key '" + key + "': n must be from 2 to 10,000");
  std::string scale = "linear";
  if (const toml::node* sn = t.get("scale")) {
    if (!sn->is_string()) bad(where, "key '" + key + "': scale must be \"linear\" or \"log\"");
    scale = sn->as_string()->get();
  }
  if (scale != "linear" && scale != "log") bad(where, "key '" + key + "': scale must be \"linear\" or \"log\"");
  if (scale == "log" && !(from > 0 && to > 0)) bad(where, "key '" + key + "': a log range needs from > 0 and to > 0");
  for (std::int64_t k = 0; k < n; ++k) {
    const double f = static_cast<double>(k) / static_cast<double>(n - 1);
    double v = scale == "log" ? from * std::pow(to / from, f) : from + (to - from) * f;
    if (k == n - 1) v = to;  // the end exactly
    out.push_back(exact_number(v));
  }
  return out;
}

void walk_vary(const toml::table& t, const std::string& prefix, SweepSpec& s) {
  for (const auto& [name, node] : t) {
    const std::string key = prefix.empty() ? std::string(name.str()) : prefix + "." + std::string(name.str());
    const std::string where = s.source + ":" + std::to_string(node.source().begin.line);
    SweepAxis a{key, {}, static_cast<int>(node.source().begin.line), static_cast<int>(node.source().begin.column)};
    if (const toml::array* arr = node.as_array()) {
      if (arr->empty()) bad(where, "key '" + key + "': an empty list of values");
      for (const toml::node& v : *arr) a.values.push_back(value_text(v, where, key));
    } else if (const toml::table* sub = node.as_table()) {
      if (sub->contains("from") || sub->contains("to")) {
        a.values = range_values(*sub, where, key);
      } else {
        walk_vary(*sub, key, s);
        continue;
      }
    } else {
      bad(where, "key '" + key +
                     "': give a list of values or a range {from, to, n} to vary it (a single value "
                     "belongs in [set])");
    }
    std::set<std::string> seen;
    for (const auto& v : a.values)
      if (!seen.insert(v).second) bad(where, "key '" + key + "': the value " + v + " is listed twice");
    for (const auto& other : s.axes)
      if (other.key == key) bad(where, "key '" + key + "' is varied twice");
    s.axes.push_back(std::move(a));
  }
}

void walk_set(const toml::table& t, const std::string& prefix, SweepSpec& s) {
  for (const auto& [name, node] : t) {
    const std::string key = prefix.empty() ? std::string(name.str()) : prefix + "." + std::string(name.str());
    const std::string where = s.source + ":" + std::to_string(node.source().begin.line);
    if (const toml::table* sub = node.as_table()) {
      walk_set(*sub, key, s);
      continue;
    }
    s.sets.emplace_back(key, value_text(node, where, key));
  }
}

// One [[skip]] entry: varied keys (dotted or nested) -> a value or a list of values, each one of
// the key's [vary] values (a value the product never takes would skip nothing: refused).
void walk_skip(const toml::table& t, const std::string& prefix, const std::string& where, SweepSpec& s,
               SweepSkip& out) {
  for (const auto& [name, node] : t) {
    const std::string key = prefix.empty() ? std::string(name.str()) : prefix + "." + std::string(name.str());
    if (const toml::table* sub = node.as_table()) {
      walk_skip(*sub, key, where, s, out);
      continue;
    }
    const auto axis = std::find_if(s.axes.begin(), s.axes.end(), [&](const SweepAxis& a) { return a.key == key; });
    if (axis == s.axes.end()) bad(where, "[[skip]] key '" + key + "' is not a varied key; a skip names [vary] keys");
    std::vector<std::string> values;
    if (const toml::array* arr = node.as_array()) {
      if (arr->empty()) bad(where, "[[skip]] key '" + key + "': an empty list of values");
      for (const toml::node& v : *arr) values.push_back(value_text(v, where, key));
    } else {
      values.push_back(value_text(node, where, key));
    }
    for (const auto& v : values)
      if (std::find(axis->values.begin(), axis->values.end(), v) == axis->values.end())
        bad(where, "[[skip]] key '" + key + "': " + v + " is not one of its [vary] values");
    out.keys.emplace_back(key, std::move(values));
  }
}

// Characters kept in folder names; everything else becomes '_'.
std::string safe(const std::string& v) {
  std::string out;
  for (char c : v) out += (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '+') ? c : '_';
  return out;
}

}  // namespace

SweepSpec parse_sweep(const std::string& text, const std::string& source) {
  SweepSpec s;
  s.source = source;
  toml::table t;
  try {
    t = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    bad(source + ":" + std::to_string(e.source().begin.line),
        std::string("TOML syntax: ") + std::string(e.description()));
  }
  for (const auto& [name, node] : t) {
    const std::string k(name.str());
    const std::string where = source + ":" + std::to_string(node.source().begin.line);
    if (k == "base") {
      if (!node.is_string()) bad(where, "'base' must be the path of a scene file (a string)");
      s.base_scene = node.as_string()->get();
      if (!s.base_scene.empty()) {
        std::filesystem::path p(s.base_scene);
        if (p.is_relative()) p = std::filesystem::path(source).parent_path() / p;
        s.base_scene = p.lexically_normal().string();
      }
    } else if (k == "vary") {
      if (!node.is_table()) bad(where, "'vary' must be a table of scene keys");
      walk_vary(*node.as_table(), "", s);
    } else if (k == "set") {
      if (!node.is_table()) bad(where, "'set' must be a table of scene keys");
      walk_set(*node.as_table(), "", s);
    } else if (k == "skip") {
      if (!node.is_array_of_tables()) bad(where, "'skip' must be [[skip]] tables of varied keys");
    } else {
      bad(where, "unknown key '" + k + "' in a sweep file; allowed: base, [vary], [set], [[skip]]");
    }
  }
  // toml++ iterates a table in key order; the file's order is the one users mean
  std::stable_sort(s.axes.begin(), s.axes.end(), [](const SweepAxis& a, const SweepAxis& b) {
    return std::pair(a.line, a.column) < std::pair(b.line, b.column);
  });
  if (s.axes.empty()) bad(source, "nothing to vary: add a [vary] table, e.g. [vary] intruder.psi = [10, 100]");
  if (const toml::array* skips = t["skip"].as_array()) {  // after [vary]: a skip names its keys and values
    for (const toml::node& n : *skips) {
      const toml::table& e = *n.as_table();
      SweepSkip sk;
      sk.line = static_cast<int>(n.source().begin.line);
      const std::string where = source + ":" + std::to_string(sk.line);
      walk_skip(e, "", where, s, sk);
      if (sk.keys.empty()) bad(where, "an empty [[skip]] would skip every case; name varied keys and values");
      s.skips.push_back(std::move(sk));
    }
  }
  for (const auto& [k, v] : s.sets)
    for (const auto& a : s.axes)
      if (a.key == k) bad(source + ":" + std::to_string(a.line), "key '" + k + "' is both varied and set");
  return s;
}

std::string case_name(const std::vector<std::pair<std::string, std::string>>& values) {
  auto leaf = [](const std::string& k) {
    const auto p = k.rfind('.');
    return p == std::string::npos ? k : k.substr(p + 1);
  };
  std::string out;
  for (const auto& [k, v] : values) {
    std::string label = leaf(k);
    for (const auto& [k2, v2] : values)
      if (k2 != k && leaf(k2) == label) {
        label = k;
        std::replace(label.begin(), label.end(), '.', '-');
        break;
      }
    out += (out.empty() ? "" : "_") + label + "=" + safe(v);
  }
  return out;
}

std::vector<SweepCase> expand_sweep(const SweepSpec& spec, std::size_t* skipped) {
  Scene base;
  if (spec.base_scene.empty()) {
    base = quick_scene();
  } else {
    namespace fs = std::filesystem;
    std::error_code ec;  // the non-throwing form: a name too long for the file system is bad input too
    if (!fs::is_regular_file(spec.base_scene, ec))
      bad(spec.source, "base scene '" + spec.base_scene + "' is not a readable file" +
                           (ec ? " (" + ec.message() + ")" : std::string()));
    base = load_scene(spec.base_scene);
  }
  for (const auto& [k, v] : spec.sets) {
    try {
      apply_setting(base, k + "=" + v);
    } catch (const ParameterError& e) {
      bad(spec.source + " [set]", e.what());
    }
  }
  std::size_t total = 1;
  for (const auto& a : spec.axes) {
    total *= a.values.size();
    if (total > 100000) bad(spec.source, "more than 100,000 cases");
  }
  std::vector<SweepCase> cases;
  std::set<std::string> names;
  std::vector<std::size_t> idx(spec.axes.size(), 0);
  auto advance = [&] {
    for (std::size_t a = spec.axes.size(); a-- > 0;) {  // the last axis fastest
      if (++idx[a] < spec.axes[a].values.size()) break;
      idx[a] = 0;
    }
  };
  auto is_skipped = [&] {
    for (const SweepSkip& sk : spec.skips) {
      bool all = true;
      for (const auto& [key, values] : sk.keys) {
        std::size_t a = 0;
        while (a < spec.axes.size() && spec.axes[a].key != key) ++a;  // parse_sweep checked it is varied
        all = all && a < spec.axes.size() &&
              std::find(values.begin(), values.end(), spec.axes[a].values[idx[a]]) != values.end();
      }
      if (all) return true;
    }
    return false;
  };
  if (skipped) *skipped = 0;
  for (std::size_t c = 0; c < total; ++c) {
    if (is_skipped()) {
      if (skipped) ++*skipped;
      advance();
      continue;
    }
    SweepCase sc;
    Scene s = base;
    for (std::size_t a = 0; a < spec.axes.size(); ++a) {
      const SweepAxis& ax = spec.axes[a];
      sc.values.emplace_back(ax.key, ax.values[idx[a]]);
      try {
        apply_setting(s, ax.key + "=" + ax.values[idx[a]]);
      } catch (const ParameterError& e) {
        bad(spec.source + ":" + std::to_string(ax.line), e.what());
      }
    }
    sc.name = case_name(sc.values);
    try {
      validate_scene(s, "case " + sc.name);
    } catch (const ParameterError& e) {  // blame the line of the varied key the message names, if any
      std::string where = spec.source;
      for (const SweepAxis& ax : spec.axes)
        if (std::string(e.what()).find("'" + ax.key + "'") != std::string::npos) {
          where += ":" + std::to_string(ax.line);
          break;
        }
      bad(where, e.what());
    }
    if (!names.insert(sc.name).second) bad(spec.source, "two cases would share the folder name " + sc.name);
    cases.push_back(std::move(sc));
    advance();
  }
  if (cases.empty()) bad(spec.source, "every case is skipped by [[skip]]");
  return cases;
}

std::vector<double> refine_points(std::vector<std::pair<double, int>> known, double rel_width) {
  std::sort(known.begin(), known.end());
  std::vector<double> out;
  for (std::size_t i = 0; i + 1 < known.size(); ++i) {
    const auto [lo, rlo] = known[i];
    const auto [hi, rhi] = known[i + 1];
    if (rlo == rhi || hi <= lo) continue;
    const double width = lo > 0 ? (hi - lo) / lo : (hi - lo) / std::max(std::abs(hi), 1e-300);
    if (width <= rel_width) continue;
    out.push_back(lo > 0 && hi > 0 ? std::sqrt(lo * hi) : 0.5 * (lo + hi));
  }
  return out;
}

}  // namespace qs
