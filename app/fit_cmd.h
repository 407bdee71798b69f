#pragma once
// `quicksand fit`: C_D (and k) of the analytic model fitted to result files: Z_max of the
// arrested runs (Eq. 8) and whole depth-time curves; the runs' parameters read typed through the
// scene's key table, the wall friction mixed as the simulator mixes it (mixed_friction).

#include <string>
#include <vector>

#include "app/model_keys.h"
#include "sim/frame.h"
#include "sim/model/penetration.h"

namespace qs {

struct FitCmdOptions {
  std::vector<std::string> files;
  std::vector<std::string> sets;  // model keys applied to every run: eps, mu_w, K, g (others come from the run)
  std::string out;                // plot file (PNG)
  bool overwrite = false;
  bool drag = true;  // fit k too (whole curves)
  bool plot = true;  // write the plot (needs GL)
  std::string gl = "osmesa";
  int width = 1600, height = 700;
};
int cmd_fit(const FitCmdOptions& o);

/// What the model needs of one result file: its parameters as the model reads them, typed through
/// the scene's key table (scene_from_parameters: d_i, rho_i, rho_p, the box width as D, mu_w =
/// mixed_friction(mu_bed, mu_wall) as the simulator mixes frictions), the
/// porosity from the first frame below the free surface; `over` sets eps, mu_w, K or g), the bed
/// depth H (m), its samples, regime, deepest point (m), zeta and a name (its folder).
struct RunForModel {
  model::Params p;
  double H = 0, z_max = 0, zeta = 0;
  double grain_max = 0;  // m, the bed's largest grain d_p (1 + spread)
  std::string regime, name;
  std::vector<KinematicsSample> samples;
};
RunForModel read_run_for_model(const std::string& file, const ModelInput& over = {});

}  // namespace qs
