#pragma once
// `quicksand model`: the analytic penetration model for given parameters, or a sweep of one
// parameter as CSV + plot. Its siblings: `fit` (fit_cmd.h) and `compare-experiments`
// (compare_cmd.h); the keys are model_keys.h's. The physics lives in sim/model; this file
// reads parameters and writes tables, CSV and plots. Nothing existing is overwritten without
// --overwrite.

#include <string>
#include <vector>

#include "app/model_keys.h"
#include "sim/frame.h"
#include "sim/model/penetration.h"

namespace qs {

/// Everything `model` reports for one parameter set.
struct ModelReport {
  model::Params p;
  double H = 0;
  double psi = 0, psi_c = 0;
  bool arrests = false;
  double z_eq8 = 0, z_eq10 = 0, z_drag = 0;  // m (z_eq8, z_drag: only when arrests)
  bool has_vt = false;
  double v_t = 0;                                         // m/s
  std::string regime;                                     // arrested | terminal-velocity | accelerating | undetermined
  double t_stop = 0, z_stop = 0, v_stop = 0, v_peak = 0;  // the trajectory to the first stop or the floor
};
ModelReport evaluate(const model::Params& p, double H, double d_p);

struct ModelCmdOptions {
  std::vector<std::string> sets;
  std::string sweep;  // "key=lo:hi[:n]"
  std::string out;    // sweep output prefix (PREFIX.csv, PREFIX.png)
  bool overwrite = false;
  bool plot = true;  // also PREFIX.png (needs GL)
  std::string gl = "osmesa";
  int width = 1600, height = 700;
};
int cmd_model(const ModelCmdOptions& o);

/// n + 1 samples of the model's trajectory, evenly spaced in time up to t_end, as the DEM's
/// kinematics samples (for the regime classifier and the plots).
std::vector<KinematicsSample> model_samples(const model::Params& p, double H, double t_end, int n);

}  // namespace qs
