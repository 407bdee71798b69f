#pragma once
// `quicksand fit`: C_D (and k) of the analytic model fitted to result files: Z_max of the
// arrested runs (Eq. 8) and whole depth-time curves; the runs' parameters read typed through the
// scene's key table, the wall friction mixed as the simulator mixes it (mixed_friction).

#include <map>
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

/// A RunForModel without its samples as "figures.<field>" = value pairs (numbers exact): what a
/// sweep keeps of a finished case beside its status (app/sweep_folder.h), so that the figures can
/// place the case in Z_max(psi), the fits and the regime map when its run file is gone.
std::vector<std::pair<std::string, std::string>> record_fields(const RunForModel& r);
/// Back from those pairs (the rest of a record is ignored; no samples); a field missing or not a
/// number throws ParameterError naming `file` and the field.
RunForModel run_for_model_from_record(const std::map<std::string, std::string>& fields, const std::string& file);

}  // namespace qs
