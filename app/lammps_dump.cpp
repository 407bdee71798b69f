#include "app/lammps_dump.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sim/core.h"

namespace qs {

namespace {

[[noreturn]] void bad(const std::string& where, const std::string& what) { throw ParameterError(where + ": " + what); }

bool to_num(const std::string& s, double& v) {
  const char* b = s.data();
  const char* e = b + s.size();
  while (b < e && (*b == ' ' || *b == '\t' || *b == '\r')) ++b;
  while (e > b && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r')) --e;
  if (b < e && *b == '+') ++b;
  const auto [p, ec] = std::from_chars(b, e, v);
  return ec == std::errc() && p == e && std::isfinite(v);
}

}  // namespace

std::vector<DumpBlock> read_dump(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(path, ec) && !fs::is_regular_file(path, ec)) bad(path, "not a regular file; expected a LAMMPS dump");
  std::ifstream in(path, std::ios::binary);
  if (!in) bad(path, "cannot open the dump");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return parse_dump(text, path);
}

std::vector<DumpBlock> parse_dump(const std::string& text, const std::string& path) {
  std::istringstream in(text);
  std::vector<DumpBlock> out;
  std::string line;
  long ln = 0;
  DumpBlock cur;
  double pending_time = -1;
  long expect = -1;
  bool have_step = false;
  const auto at = [&] { return path + ":" + std::to_string(ln); };
  auto next = [&](std::string& l) {
    if (!std::getline(in, l)) bad(at(), "the dump ends inside a block");
    ++ln;
  };
  auto number = [&](const std::string& l, const char* what) {
    double v = 0;
    if (!to_num(l, v)) bad(at(), std::string("expected ") + what + ", found '" + l.substr(0, 40) + "'");
    return v;
  };
  while (std::getline(in, line)) {
    ++ln;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line == "ITEM: TIME") {
      next(line);
      pending_time = number(line, "a finite time");
    } else if (line == "ITEM: TIMESTEP") {
      next(line);
      const double st = number(line, "a step number");
      if (st < 0 || st > 9e15 || st != std::floor(st)) bad(at(), "the step " + line + " is not an integer >= 0");
      cur = {};
      cur.step = static_cast<std::int64_t>(st);
      cur.time = pending_time;
      pending_time = -1;
      have_step = true;
    } else if (line.rfind("ITEM: NUMBER OF", 0) == 0) {
      next(line);
      const double n = number(line, "a count");
      if (n < 0 || n > 100000000 || n != std::floor(n)) bad(at(), "a count of '" + line + "'; allowed: 0 .. 100000000");
      expect = static_cast<long>(n);
    } else if (line.rfind("ITEM: BOX BOUNDS", 0) == 0) {
      for (int k = 0; k < 3; ++k) next(line);
    } else if (line.rfind("ITEM: ATOMS", 0) == 0 || line.rfind("ITEM: ENTRIES", 0) == 0) {
      if (expect < 0 || !have_step) bad(at(), "ITEM: ATOMS/ENTRIES before ITEM: TIMESTEP and ITEM: NUMBER OF");
      std::stringstream ss(line.substr(line.find(':') + 1));
      std::string w;
      ss >> w;  // ATOMS / ENTRIES
      while (ss >> w) cur.columns.push_back(w);
      if (cur.columns.empty()) bad(at(), "no columns named");
      cur.rows.reserve(static_cast<std::size_t>(std::min<long>(expect, 1 << 20)));
      for (long r = 0; r < expect; ++r) {
        next(line);
        std::stringstream rs(line);
        std::vector<double> row;
        for (std::string v; rs >> v;) row.push_back(number(v, "a finite number"));
        if (row.size() != cur.columns.size())
          bad(at(), "a row of " + std::to_string(row.size()) + " values under " + std::to_string(cur.columns.size()) +
                        " columns");
        cur.rows.push_back(std::move(row));
      }
      out.push_back(std::move(cur));
      cur = {};
      expect = -1;
      have_step = false;
    } else if (!line.empty()) {
      bad(at(), "not a LAMMPS text dump line: '" + line.substr(0, 60) + "'");
    }
  }
  return out;
}

std::size_t dump_column(const DumpBlock& b, const std::string& name, const std::string& file) {
  const auto it = std::find(b.columns.begin(), b.columns.end(), name);
  if (it == b.columns.end()) bad(file, "the dump has no column '" + name + "' (written by an exported deck?)");
  return static_cast<std::size_t>(it - b.columns.begin());
}

}  // namespace qs
