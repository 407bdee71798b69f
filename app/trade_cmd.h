#pragma once
// `quicksand trade`: the speed/accuracy trade, measured (issue 12, docs/trade.md).
//
// Design note: a study is a list of variants (the reference and one setting of one lever each:
// the time-step fraction, the contact-duration rule, the stiffness, the skin, the contact law, the
// frozen far field, the settling criterion, the bed's width and depth, the output interval, the
// presets). Each variant is an ordinary sweep (app/sweep.h) over the same cases (zeta x psi) and
// the same ensemble members (release positions along the surface, intruder.offset) in
// DIR/<variant>/, its sweep file written to DIR/specs/<variant>.toml, so the study is resumable
// exactly as a sweep is: finished cases are never run again, interrupted ones resume, and a
// changed study is refused. Variants run in the order of the list (the reference and the presets
// first), one at a time. After each variant the table (DIR/trade.csv, DIR/trade.md) is rebuilt
// from whatever has finished: per variant and case the ensemble's cost ratio against the
// reference's (particle-steps, and wall time: noisy on a shared machine), the errors of the
// ensemble means in Z_max, peak speed, v_t (where both have one) and stop time, the standard
// error of the Z_max difference and the reference's single-run scatter (the noise floor: the
// sinking is chaotic, so one run per variant cannot resolve a few per cent), and whether the
// regime is the same; DIR/pareto.png plots the cost ratio (particle-steps) against the worst
// |Z_max error| over the cases, with its standard error, one series per lever. The table is a
// pure function of the sweeps' CSV rows (trade_rows), tested. A variant may narrow the cases
// (TradeVariant::axes) and may be exact: an output interval changes what is written, not the
// stepping, so it runs at the cheapest case only, and the table checks each member's final state
// hash against the reference's. A variant with fewer finished runs than it plans is named under
// the table and drawn hollow.

#include <string>
#include <vector>

namespace qs {

struct TradeVariant {
  std::string name;                                       // folder name, e.g. "dt=0.1"
  std::string lever;                                      // series of the Pareto plot, e.g. "time step (x t_R)"
  std::string label;                                      // the lever's value as shown, e.g. "0.1"
  std::vector<std::pair<std::string, std::string>> sets;  // scene keys of this variant
  // Axes of the study this variant narrows (key, TOML list), e.g. {"intruder.psi", "[35]"}: it runs
  // at those cases only (with every member), and is complete when it has them.
  std::vector<std::pair<std::string, std::string>> axes{};
  // The variant must give the reference's trajectory bit for bit (an output interval, say): the
  // table checks each member's final state hash against the reference's same member.
  bool exact = false;
  // The runs the study plans for it: the members x the cases it keeps (set by `trade`); 0 when
  // unknown (the table then counts the reference's finished runs at its cases).
  int planned_runs = 0;
};

/// The items of a TOML list "[a, b]" (spaces, tabs and quotes dropped).
std::vector<std::string> trade_list_items(const std::string& list);
/// Whether two values of a sweep axis are the same: numerically when both are numbers ("3.5",
/// "3.50"), else as text.
bool trade_same_value(const std::string& a, const std::string& b);
/// Whether variant v runs the case (zeta, psi): v.axes does not narrow it away.
bool trade_planned(const TradeVariant& v, const std::string& zeta, const std::string& psi);
/// The sweep file of variant v in a study of `members` release positions `spacing` m apart (the
/// text DIR/specs/<variant>.toml holds; a changed text, but for its opening comment
/// (trade_spec_resumes), is refused on resume). base: the base
/// scene's absolute path, "" for the built-in quick scene.
std::string trade_spec_text(const TradeVariant& v, const std::string& base, bool quick, int members, double spacing);
/// Whether the spec file text `existing` resumes as `text`: the same, or the same but for the
/// opening "# quicksand trade: ..." comment (a comment; the sweep reads the rest). Specs written
/// before the header named its lever ("# quicksand trade:  x the release positions") so resume.
bool trade_spec_resumes(const std::string& existing, const std::string& text);

/// The study's variants, reference first. quick: the reduced list of the CI test. The bed's
/// width and depth levers are half the base scene's (and, for depth, 1.5x), at the same grain
/// size; with bed.file (a given packing) the bed levers (width, depth, seed) are left out.
struct Scene;
std::vector<TradeVariant> trade_variants(bool quick, const Scene& base);

/// One finished (or not) case of one variant, as read from its sweep.csv.
struct TradeCase {
  std::string variant, zeta, psi;
  std::string regime, status;
  double z_max = 0, v_peak = 0, v_terminal = -1, stop_time = 0, steps = 0, wall = 0;
  double particles = 0;      // bed count + 1
  std::string member;        // the ensemble member: its release offset (intruder.offset, m); "" = the only one
  std::string state_hash{};  // the final state's hash (hex) from the case's sweep record; "" = none
  std::string reason{};      // the sweep's reason for how the run ended (a failed run's error)
};

/// A row of the table: a variant's ensemble at one zeta and psi against the reference's ensemble
/// there (the members are release positions on the same packing; one member = one run). Errors
/// are of the ensemble means, relative to the reference's mean; se_zmax is the standard error of
/// that difference, sqrt(sd_v^2 / n_v + sd_r^2 / n_r) / mean_r (0 when the reference has fewer
/// than two members), and noise_zmax the reference's single-run scatter, sd_r / mean_r. A variant with
/// fewer members than the reference (still running) is compared with the reference's same
/// members, a side with one run taking the whole reference ensemble's sd in the standard error.
struct TradeRow {
  std::string variant, lever, label, zeta, psi, regime, ref_regime;  // regimes: the members' majority
  int n = 0, n_ref = 0;                  // finished members of the variant and of the reference
  double cost_steps = 0, cost_wall = 0;  // variant / reference, ensemble means: particle-steps and wall seconds
  double err_zmax = 0, err_vpeak = 0, err_stop = 0;
  double err_vt = 0;
  double se_zmax = 0, noise_zmax = 0;
  bool has_vt = false, same_regime = false;
  int regime_agree = 0;  // members of the variant whose regime is the reference's majority regime
  // exact variants: members whose final state hash was compared with the reference's same member
  // (a member without a hash on either side is not), and how many of them were equal
  int hash_checked = 0, hash_equal = 0;
  bool exact = false;  // the variant is exact (the check applies)
};

/// One row per variant and (zeta, psi) that has finished members on both sides, in the order the
/// variant's cases first appear.
std::vector<TradeRow> trade_rows(const std::vector<TradeVariant>& variants, const std::vector<TradeCase>& cases);

/// The table as Markdown (one line per variant and case), then the runs of `cases` that ended
/// failed (status "failed": the lever's numerics broke there; they are in no row), per variant and
/// case with the first one's reason, the variants (the reference included) that have fewer ended
/// runs (finished or failed) than they plan, and those of `variants` with none.
std::string trade_markdown(const std::vector<TradeRow>& rows, const std::vector<TradeVariant>& variants = {},
                           const std::vector<TradeCase>& cases = {});

struct TradeOptions {
  std::string scene;              // base scene file; empty = the built-in quick scene
  std::string outdir;             // default: trade/<scene name>, or trade/quick-test with --quick
  bool quick = false;             // the CI variant: one case, few levers, the scene's (tiny) bed
  std::vector<std::string> only;  // run only these variants (names); the reference always
  int members = 0;                // release positions per case; 0: 3 (1 with --quick)
  double member_spacing = 0;      // m between release positions; 0: 2 bed diameters
  int jobs = 1;
  int threads = 0;  // threads per case; 0 = SLURM_CPUS_PER_TASK, else cores / jobs
  bool retry_failed = false, no_plot = false, quiet = false;
  std::string gl = "osmesa";
};

/// Runs (or continues) the study and writes the table and the plot; 0 when every case finished.
int cmd_trade(const TradeOptions& o);

}  // namespace qs
