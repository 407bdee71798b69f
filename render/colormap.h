#pragma once
// Colour maps for the renderer: a table of RGB entries in [0, 1], read from
// assets/colormaps/<name>.txt of the bundled files (render/bundled.h) (one entry a line, "r g b"; blank lines and lines
// starting with '#' are skipped). assets/colormaps/README.md gives each table's source and licence.
//
// map(t) clamps t to [0, 1] (NaN counts as 0), interpolates linearly between the two nearest
// entries (entry k sits at t = k / (n - 1)) and rounds each channel to 8 bits: map(0) is the first
// entry, map(1) the last.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace qs {

class Colormap {
 public:
  /// Reads assets/colormaps/<name>.txt of the bundled files (render/bundled.h). `name` is letters, digits, '_' and '-'
  /// only. Throws ParameterError naming the file (cannot open, or the bad line) or the bad name.
  static Colormap load(const std::string& name);

  /// A map from a table given in code (at least 2 entries, each channel in [0, 1]).
  static Colormap from_table(std::string name, std::vector<std::array<double, 3>> table);

  /// The 8-bit colour at t (clamped to [0, 1]), linearly interpolated.
  std::array<std::uint8_t, 3> map(double t) const;

  const std::string& name() const { return name_; }
  std::size_t size() const { return table_.size(); }
  /// Entry k of the table, channels in [0, 1].
  const std::array<double, 3>& entry(std::size_t k) const { return table_.at(k); }

 private:
  Colormap(std::string name, std::vector<std::array<double, 3>> table);
  std::string name_;
  std::vector<std::array<double, 3>> table_;
};

}  // namespace qs
