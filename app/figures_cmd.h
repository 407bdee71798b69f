#pragma once
// `quicksand figures DIR`: the paper's figures from a sweep folder (docs/sweeps.md): the Fig. 2
// family (depth and velocity vs time for every psi, one figure per zeta), Z_max / d_i vs psi with
// the seeds' spread and the fitted model, and the regime map in the (psi, zeta) plane.
//
// Design note: reading (the sweep's summary and run files) is apart from building the panels,
// which are pure functions of plain case records and fits, so the figures are testable without
// running a sweep and without GL; drawing is render/plot.h's. The model's constants come from the
// runs themselves (app/model_cmd.h, read_run_for_model) and are fitted here:
//  * Eq. 8 per zeta: C_D from the Z_max of that zeta's arrested cases (fit_zmax);
//  * Eq. 8 shared: one C_D for the arrested cases of every zeta;
//  * the drag-extended model: C_D and k from the whole depth-time curves of every case (fit_curves).
// psi_c = C_D delta_b eta / xi_b (Eq. 8's limit) is drawn for the shared C_D.

#include <map>
#include <string>
#include <vector>

#include "render/plot.h"
#include "sim/frame.h"
#include "sim/model/penetration.h"

namespace qs {

/// One finished case of a sweep, as the figures need it.
struct FigureCase {
  std::string name;
  model::Params p;  // the run's model parameters (C_D, k unused)
  double zeta = 0, psi = 0;
  double H = 0;          // m, bed depth
  double grain_max = 0;  // m, the bed's largest grain d_p (1 + spread)
  double z_max = 0;      // m
  std::string regime;
  std::vector<KinematicsSample> samples;
};

/// The model fitted to the cases.
struct SweepFits {
  std::map<double, double> C_D_zeta, sigma_zeta;  // Eq. 8 per zeta (zetas with an arrested case)
  double C_D_shared = 0, sigma_shared = 0, rms_shared = 0;
  double C_D_drag = 0, k_drag = 0;  // drag-extended model, from the curves
  // The quasi-2D slab area: the intruder meets one layer of grains, so its resisting area is
  // A = d_i d_p (not the paper's pi d_i^2); one C for every zeta (model::Params::slab = d_p: the
  // group C_D delta_b eta / (xi_b psi) of Eq. 8 gains a = 1 / (pi zeta)).
  double C_slab = 0, sigma_slab = 0, rms_slab = 0;
  // The slab area with the Janssen ratio K fitted too (model::fit_zmax_with_K): C and K shared.
  double C_slab_K = 0, K_slab = 0, sigma_K_slab = 0, rms_slab_K = 0;
  double C_D_shared_K = 0, K_shared = 0, rms_shared_K = 0;  // the paper's area with K fitted too
  bool have_shared = false, have_drag = false, have_slab = false, have_slab_K = false;
};

/// The model parameters of a case under the slab area (slab = d_i / zeta = d_p) with coefficient C
/// and no drag (k = 0).
model::Params slab_params(model::Params p, double zeta, double C);

SweepFits fit_sweep(const std::vector<FigureCase>& cases);

/// For each case that reached the floor (accelerating, terminal velocity or decelerating): the depth span of its
/// final speed plateau, as a fraction of H, at a band of +-5, 10 and 20 % (the classifier's rule,
/// sim/regime.h, with any span accepted), and the mean speed over the +-10 % one. It shows how
/// far each case is from the terminal-velocity regime, and how much that depends on the band.
struct FinalPlateau {
  std::string name;
  double span[3] = {0, 0, 0};  // at +-5 %, 10 %, 20 %
  double v10 = 0;              // m/s
};
std::vector<FinalPlateau> final_plateaus(const std::vector<FigureCase>& cases);

/// The located boundaries at each zeta: geometric midpoints between neighbouring psi whose
/// (majority) regimes differ, with the two psi that bracket them.
struct Boundary {
  double zeta, psi_lo, psi_hi;
  std::string below, above;  // regimes on either side
};
std::vector<Boundary> regime_boundaries(const std::vector<FigureCase>& cases);

/// Depth (mm) and velocity (m/s) vs t for every case at this zeta (the first case per psi), one
/// series per psi in increasing order.
std::vector<Axes> fig2_panels(const std::vector<FigureCase>& cases, double zeta);
/// Z_max / d_i vs psi (log axis), four panels with the same data, one colour per zeta: the mean
/// over the cases (seeds) of arrested cases as markers, +-1 sd as bars, the not-arrested cases'
/// deepest points in grey; and the model in the zeta's colour: (1) Eq. 8 with C_D fitted per zeta,
/// (2) Eq. 8 with one shared C_D and psi_c(zeta) as a vertical line, (3) the drag-extended model,
/// (4) Eq. 8 with the quasi-2D slab area and one C, psi_c(zeta) as a vertical line.
std::vector<Axes> zmax_panels(const std::vector<FigureCase>& cases, const SweepFits& fits);
/// Regime of every case in (log psi, zeta), coloured by regime, the located boundaries, and the
/// model's psi_c(zeta) with the shared C_D.
Axes regime_map_panel(const std::vector<FigureCase>& cases, const SweepFits& fits);

/// A case the figures leave out: its name and why (its sweep status, e.g. "not started", or what
/// is wrong with its files).
struct NotDrawn {
  std::string name, why;
  bool fault = false;  // a finished case whose files cannot be read: always named one by one
};

/// The lines `figures` prints for the cases it leaves out: one per status ("  not started (89):
/// a, b, ... and 79 more (sweep.csv lists them)", at most `names` names each), then each fault.
std::string describe_not_drawn(const std::vector<NotDrawn>& cases, std::size_t names = 10);

struct FiguresOptions {
  std::vector<std::string> dirs;  // the sweep folders (their finished cases drawn together)
  std::string outdir;             // default: the first DIR/figures
  bool overwrite = false;
  std::string gl = "osmesa";
  int width = 1600, height = 700;
};

/// Reads each DIR/sweep.csv and the finished cases' run files (several folders: e.g. a map and
/// the corner of it re-run at another preset), prints the table of what they show and the fits,
/// and writes fig2-zeta<Z>.png, zmax.png and regime-map.png. ParameterError for a folder without
/// a summary, no finished case in all, or existing figures without --overwrite.
int cmd_figures(const FiguresOptions& o);

}  // namespace qs
