#include "render/colormap.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "render/bundled.h"
#include "sim/core.h"

namespace qs {

Colormap::Colormap(std::string name, std::vector<std::array<double, 3>> table)
    : name_(std::move(name)), table_(std::move(table)) {}

Colormap Colormap::from_table(std::string name, std::vector<std::array<double, 3>> table) {
  if (table.size() < 2) {
    throw ParameterError("colormap '" + name + "': " + std::to_string(table.size()) +
                         " entries; at least 2 are needed");
  }
  for (const auto& c : table) {
    for (double v : c) {
      if (!(v >= 0.0 && v <= 1.0)) throw ParameterError("colormap '" + name + "': a channel is outside [0, 1]");
    }
  }
  return Colormap(std::move(name), std::move(table));
}

Colormap Colormap::load(const std::string& name) {
  const bool ok_name = !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  });
  if (!ok_name) {
    throw ParameterError("colormap = '" + name + "' is not a colour map name (letters, digits, '_', '-')");
  }
  const std::string path = bundled_path("assets/colormaps/" + name + ".txt");
  std::ifstream in(path);
  if (!in) throw ParameterError("colormap '" + name + "': cannot open " + path);
  std::vector<std::array<double, 3>> table;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream is(line);
    std::array<double, 3> c{};
    std::string rest;
    if (!(is >> c[0] >> c[1] >> c[2]) || (is >> rest) ||
        !std::all_of(c.begin(), c.end(), [](double v) { return v >= 0.0 && v <= 1.0; })) {
      throw ParameterError(path + ":" + std::to_string(line_no) + ": expected three numbers in [0, 1] (r g b)");
    }
    table.push_back(c);
  }
  if (table.size() < 2) {
    throw ParameterError(path + ": " + std::to_string(table.size()) + " entries; at least 2 are needed");
  }
  return Colormap(name, std::move(table));
}

std::array<std::uint8_t, 3> Colormap::map(double t) const {
  if (!(t >= 0.0)) t = 0.0;  // NaN too
  if (t > 1.0) t = 1.0;
  const double s = t * static_cast<double>(table_.size() - 1);
  std::size_t k = static_cast<std::size_t>(std::floor(s));
  if (k >= table_.size() - 1) k = table_.size() - 2;
  const double f = s - static_cast<double>(k);
  std::array<std::uint8_t, 3> out{};
  for (int c = 0; c < 3; ++c) {
    const double v = table_[k][c] + (table_[k + 1][c] - table_[k][c]) * f;
    out[c] = static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0));
  }
  return out;
}

}  // namespace qs
