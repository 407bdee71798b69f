#pragma once
// Files that ship with quicksand (assets/: colour maps, published experiments; examples/: scenes
// and the benchmark bed), found from any working directory: in $QUICKSAND_DATA_DIR if set, else
// beside the installed binary (<prefix>/bin/quicksand -> <prefix>/share/quicksand, as
// `cmake --install` lays them out), else in the source tree the binary was built from.

#include <string>

namespace qs {

/// The folder holding assets/ and examples/ (see above).
std::string bundled_dir();

/// bundled_dir() / relative, e.g. bundled_path("assets/colormaps/viridis.txt").
std::string bundled_path(const std::string& relative);

}  // namespace qs
