#pragma once
// `quicksand trade`: the speed/accuracy trade, measured (issue 12, docs/trade.md).
//
// Design note: a study is a list of variants (the reference and one setting of one lever each:
// the time-step fraction, the contact-duration rule, the stiffness, the skin, the contact law, the
// frozen far field, the settling criterion, the bed's width and depth, the output interval, the
// presets). Each variant is an ordinary sweep (app/sweep.h) over the same cases (zeta x psi) in
// DIR/<variant>/, its sweep file written to DIR/specs/<variant>.toml, so the study is resumable
// exactly as a sweep is: finished cases are never run again, interrupted ones resume, and a
// changed study is refused. Variants run in the order of the list (the reference and the presets
// first), one at a time. After each variant the table (DIR/trade.csv, DIR/trade.md) is rebuilt
// from whatever has finished: per variant and case the cost ratio against the reference
// (particle-steps, and wall time: noisy on a shared machine) and the errors in Z_max, peak speed,
// v_t (where both have one) and stop time, and whether the regime is the same; DIR/pareto.png
// plots the cost ratio (particle-steps) against the worst |Z_max error| over the cases, one
// series per lever. The table is a pure function of the sweeps' CSV rows (trade_rows), tested.

#include <string>
#include <vector>

namespace qs {

struct TradeVariant {
  std::string name;                                       // folder name, e.g. "dt=0.1"
  std::string lever;                                      // series of the Pareto plot, e.g. "time step (x t_R)"
  std::string label;                                      // the lever's value as shown, e.g. "0.1"
  std::vector<std::pair<std::string, std::string>> sets;  // scene keys of this variant
};

/// The study's variants, reference first. quick: the reduced list of the CI test.
std::vector<TradeVariant> trade_variants(bool quick);

/// One finished (or not) case of one variant, as read from its sweep.csv.
struct TradeCase {
  std::string variant, zeta, psi;
  std::string regime, status;
  double z_max = 0, v_peak = 0, v_terminal = -1, stop_time = 0, steps = 0, wall = 0;
  double particles = 0;  // bed count + 1
};

/// A row of the table: a variant's case against the reference's case at the same zeta and psi.
struct TradeRow {
  std::string variant, lever, label, zeta, psi, regime, ref_regime;
  double cost_steps = 0, cost_wall = 0;  // variant / reference: particle-steps and wall seconds
  double err_zmax = 0, err_vpeak = 0, err_stop = 0;
  double err_vt = 0;
  bool has_vt = false, same_regime = false;
};

/// The rows of every finished variant case that has a finished reference case.
std::vector<TradeRow> trade_rows(const std::vector<TradeVariant>& variants, const std::vector<TradeCase>& cases);

/// The table as Markdown (one line per variant and case).
std::string trade_markdown(const std::vector<TradeRow>& rows);

struct TradeOptions {
  std::string scene;              // base scene file; empty = the built-in quick scene
  std::string outdir;             // default: trade/<scene name>, or trade/quick-test with --quick
  bool quick = false;             // the CI variant: one case, few levers, the scene's (tiny) bed
  std::vector<std::string> only;  // run only these variants (names); the reference always
  int jobs = 1;
  bool retry_failed = false, no_plot = false, quiet = false;
  std::string gl = "osmesa";
};

/// Runs (or continues) the study and writes the table and the plot; 0 when every case finished.
int cmd_trade(const TradeOptions& o);

}  // namespace qs
