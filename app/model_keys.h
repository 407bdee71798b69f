#pragma once
// The model's keys (`quicksand model --set`, `fit --set`): the parameters of the analytic model
// (sim/model/penetration.h) as the command line gives them, with the scene's names for the
// quantities a scene also has and the model's short names as aliases.
//
// Design note: one row per key (key, alias, help, set, get), the model's ranges checked by the
// model itself (model::validate), the keys the scene also has (intruder.zeta, bed.diameter,
// intruder.psi) against the scene key table's ranges, the scene's "not both" rules restated for
// the two pairs the model shares with the scene (intruder.zeta / intruder.diameter, intruder.psi /
// bed.material.rho). The commands model, fit and figures read parameters only through these.

#include <string>
#include <utility>
#include <vector>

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
  double slab = 0;                 // if > 0: the slab area A = d_i (slab d_p) (Params::slab = slab d_p)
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

/// The key's scene name, for a key or its alias (ParameterError listing the keys for neither).
std::string model_key_name(const std::string& key);
/// Sets a key (or alias) to v and records it as given, by its scene name.
void set_model_key(ModelInput& in, const std::string& key, double v);
/// Whether `key` (a scene name) was given.
bool model_key_given(const ModelInput& in, const char* key);
/// A finite number from text; ParameterError "what: 'text' is not a finite number" else.
double parse_number(const std::string& what, const std::string& text);

}  // namespace qs
