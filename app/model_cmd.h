#pragma once
// The model's commands: `model` (the analytic penetration model for given parameters, or a sweep
// of one parameter as CSV + plot), `fit` (C_D, and k, fitted to result files) and
// `compare-experiments` (the model against the published data shipped in assets/experiments).
// The physics lives in sim/model; this file reads parameters, result files and data sets, and
// writes tables, CSV and plots. Nothing existing is overwritten without --overwrite.

#include <string>
#include <vector>

#include "sim/frame.h"
#include "sim/model/penetration.h"

namespace qs {

/// The model's parameters as the command line knows them: Params plus the bed depth H (for the
/// regime: the floor), and the two alternative ways to give d_i and rho_p.
struct ModelInput {
  model::Params p;
  double H = 0.8;                  // m, bed depth (the intruder meets the floor at this depth)
  double d_p = 0.005;              // m, grain diameter (for zeta, and the regime classifier's floor margin)
  double zeta = 0;                 // if > 0: d_i = zeta d_p
  double psi = 0;                  // if > 0: rho_p = rho_i / psi
  std::vector<std::string> given;  // the keys set so far, in order, by their scene names
};

/// The keys `--set` accepts, each with its unit and meaning, in the order they are listed. A
/// quantity the scene also has is named as the scene names it (intruder.diameter, intruder.zeta,
/// bed.diameter, intruder.material.rho, bed.material.rho, intruder.psi, bed.width); the model's
/// former names (d_i, zeta, d_p, rho_i, rho_p, psi, D) are accepted as aliases.
const std::vector<std::pair<std::string, std::string>>& model_keys();
/// Applies "key=value" (ParameterError naming the key, listing the allowed ones, or the value).
void apply_model_setting(ModelInput& in, const std::string& assignment);
/// d_i and rho_p resolved (zeta, psi), validated; ParameterError when zeta and d_i, or psi and
/// rho_p, are both given, or H is not > 0.
model::Params resolve(const ModelInput& in);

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
  std::string regime, name;
  std::vector<KinematicsSample> samples;
};
RunForModel read_run_for_model(const std::string& file, const ModelInput& over = {});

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
