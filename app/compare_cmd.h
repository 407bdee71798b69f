#pragma once
// `quicksand compare-experiments`: the analytic model against the published data sets shipped in
// assets/experiments (C_D from each set's force law, and fitted to its depths).

#include <string>

namespace qs {

struct CompareOptions {
  std::string data;  // folder of data sets (*.toml); default: the assets' experiments/
  std::string out;   // plot file (PNG)
  bool overwrite = false;
  bool plot = true;  // write the plot (needs GL)
  std::string gl = "osmesa";
  int width = 1600, height = 700;
};
int cmd_compare_experiments(const CompareOptions& o);

}  // namespace qs
