#pragma once
// Scenes: every parameter of a quicksand experiment, with its default, its unit and its range.
//
// Design note: one table of keys (scene_keys()) is the single source of truth: each row holds the
// key's type, default (a default Scene), unit, allowed range and consistency rule; validate_scene
// walks the table, and ranges of fields sim/ validates are sim's (sim/ranges.h). A scene file is
// TOML; each leaf "bed.count = 24000" is looked up in the table, type-checked and stored;
// unknown keys, wrong types, out-of-range values and inconsistent combinations are refused with
// the file, the line, the key and what is allowed, before anything runs. `--set key=value` goes
// through the same table. Defaults are the paper's values where it gives them (Table 1 and the
// text; ../shared/PHYSICS.md) and stated project choices where it does not.

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <set>
#include <string>
#include <variant>
#include <vector>

#include "app/paths.h"
#include "render/render_options.h"
#include "sim/material.h"
#include "sim/ranges.h"
#include "sim/regime.h"
#include "sim/world.h"

namespace qs {

struct Scene {
  std::string name = "paper-zeta2-psi100";
  // bed (paper: 24,000 spheres, d_p = 5 mm; spread and width are project choices)
  int bed_count = 24000;
  double bed_diameter = 5e-3;  // m
  double bed_spread = 0.1;     // uniform +-10 %
  double bed_width = 0.72;     // m: 24,000 discs at 2D solid fraction 0.82 make a 0.8 m bed
  int bed_dimension = 2;       // 2: quasi-2D (quicksand steps it); 3: a 3D box, prepared and run by LAMMPS
  double bed_depth = 0;        // m, the box depth along z of a 3D bed (0: unset, a 2D bed has none)
  std::uint64_t bed_seed = 1;
  std::string bed_file;  // LAMMPS data file of a settled bed (app/lammps_data.h); "" = generate and sediment one
  Material bed_material{"bed", 3.37e9, 0.15, 49.0, 0.5, 0.5, 0.0};  // rho from psi by default
  Material wall_material{"wall", 3.37e9, 0.15, 0.0, 0.5, 0.5, 0.0};
  // intruder (paper: rho_i = 4900 kg/m^3, E = 210 GPa, nu = 0.3, zeta = 2, psi = 1..350)
  double intruder_zeta = 2.0;      // d_i / d_p
  double intruder_diameter = 0.0;  // m; 0 = zeta d_p
  double intruder_psi = 100.0;     // rho_i / rho_p; sets bed.material.rho
  double intruder_offset = 0.0;    // m: the release position's offset from the box centre along x (+ right)
  Material intruder_material{"intruder", 210e9, 0.3, 4900.0, 0.5, 0.5, 0.0};
  // contact
  std::string contact_law = "hertz";
  bool contact_rolling = false;
  double contact_skin = 1e-3;  // m
  double contact_tangential_damping_ratio = 1.0;
  // time step
  std::string time_rule = "rayleigh";
  double time_dt_fraction = 0.2;
  double time_dt = 0.0;  // s, rule = fixed
  double time_impact_speed = 1.0;
  bool time_allow_unstable = false;  // skip the set-up stability check (to exercise the run-time failure detection)
  // bed preparation
  double settle_speed = 1e-5;                      // m/s, the paper's criterion
  double settle_damping = 50.0;                    // 1/s background damping while settling
  double settle_max_time = 3.0;                    // s simulated
  double settle_reequilibrate_time = 0.3;          // s simulated: limit of the re-equilibration at another rho_p
  double settle_check_interval = 1e-3;             // s simulated between speed checks
  std::string settle_cache = default_bed_cache();  // folder of settled beds (app/paths.h)
  double settle_density = 49.0;                    // kg/m^3: every bed is sedimented at this density (psi = 100)
  double settle_lattice_gap = 0.1;  // initial lattice spacing beyond the largest diameter, fraction of it
  // the experiment
  double run_max_time = 1.0;       // s after release
  double run_arrest_speed = 1e-3;  // m/s
  double run_arrest_time = 0.02;   // s: the arrest rule's window (mean speed below arrest_speed over it)
  bool run_stop_at_bottom = true;
  double run_bounce_time = 0.0;  // s to keep going after reaching the bottom
  int run_threads = 0;           // stepping threads; 0 = all cores (results do not depend on it)
  int run_parallel_grain = SimConfig<2>{}.parallel_grain;  // particles per stepping thread at least
  // output
  double output_kinematics_interval = 1e-4;  // s
  double output_frame_interval = 5e-3;       // s
  bool output_contacts = true;
  double output_flush_interval = 2.0;        // s of wall time between flushes
  double output_checkpoint_interval = 0.05;  // s simulated between checkpoints; 0 = off
  // live rendering (frames_NNNNNN.png in OUTDIR/frames, one per output frame)
  bool render_enabled = true;
  int render_width = 0, render_height = 720;  // width 0: auto, the bed's aspect (fitted_size, render/frame_scene.h)
  std::string render_gl = "osmesa";
  std::string render_color_by = "speed";
  std::string render_camera = "bed";
  double render_zoom = 4.0;
  double render_chain_threshold = kDefaultChainThreshold;
  double render_chain_force = 0.0;          // N; > 0: a fixed force scale for the chains; 0: each frame's <Fn>
  std::string render_chain_scale = "mean";  // mean | fixed | lithostatic (RenderOptions::chain_scale)
  // colour range of color_by's field (its unit); NaN, NaN = auto: fixed for the whole run from its
  // kinematics (speed 0 .. the intruder's peak speed, vy -peak .. peak), each frame's own for the rest
  double render_color_lo = std::numeric_limits<double>::quiet_NaN(), render_color_hi = render_color_lo;
  int render_fps = 30;     // frame rate of the MP4 made from the sequence (when ffmpeg exists)
  bool render_mp4 = true;  // make OUTDIR/run.mp4 at the end if ffmpeg is on the machine
  // regime classification
  RegimeCriteria regime;
  // numerics of the run: the levers of the speed/accuracy trade (app/preset.h, docs/trade.md).
  // The bed is sedimented with the keys above; the run, and the re-equilibration of the bed at the
  // run's stiffness and law before it, use these. The defaults are the reference (accurate).
  std::string preset = "accurate";            // fast | balanced | accurate: a set of the values below
  double numerics_stiffness_scale = 1.0;      // E of every material x this in the run
  double numerics_dt_fraction = 0.0;          // step fraction of the run; 0 = time.dt_fraction
  std::string numerics_time_rule = "same";    // same (time.rule) | rayleigh | contact
  double numerics_skin = 0.0;                 // m; 0 = contact.skin
  std::string numerics_law = "same";          // same (contact.law) | hertz | linear
  bool numerics_frozen_far_field = false;     // particles far from the intruder and at rest sleep
  double numerics_freeze_distance = 4.0;      // awake within this many intruder diameters of its centre
  double numerics_freeze_speed = 1e-4;        // m/s: slower than this (and its contacts quiet) may sleep
  int numerics_energy_check_interval = 1000;  // steps between energy-growth checks; 0 = off

  std::set<std::string> explicitly_set;  // keys given in the file or with --set
  // keys the built-in quick scene sets to its own values: not "given" (a --set of a key they
  // exclude, e.g. bed.material.rho beside intruder.psi, is allowed), but written to scene.toml
  std::set<std::string> base_set;

  // resolved values
  double bed_density() const;                                           // kg/m^3
  double intruder_d() const;                                            // m
  double bed_d_max() const { return bed_diameter * (1 + bed_spread); }  // m, the largest grain d_p (1 + spread)
  double release_x() const;  // m: the intruder's release x, bed.width / 2 + intruder.offset
};

using KeyValue = std::variant<std::int64_t, double, bool, std::string>;

/// One row of the key table: everything about a key, written here and nowhere else.
struct SceneKey {
  std::string key;
  enum Type { integer, real, boolean, text } type;
  std::string help;  // what `keys` prints: the description, the allowed range and unit, notes
  std::function<void(Scene&, const KeyValue&)> set;
  std::function<std::string(const Scene&)> get;  // the value as text (also what /parameters stores)
  /// Numbers: the allowed values. Checked by validate_scene, or (checked_by_sim) where sim/
  /// validates the field it feeds; sim's own ranges (sim/ranges.h) are referred to, not copied.
  std::optional<Range> range;
  std::function<double(const Scene&)> number;  // reals: the value checked against range
  bool checked_by_sim = false;
  /// Non-empty: the key is unset unless given (its range then is not checked), and this says
  /// what is used instead (`keys` shows "unset").
  std::string unset;
  /// Consistency with other keys: "" if consistent, else the complaint (checked by validate_scene).
  std::function<std::string(const Scene&)> rule;

  /// get(s), or "unset" for an unset key.
  std::string shown(const Scene& s) const;
};

const std::vector<SceneKey>& scene_keys();

/// Reads a TOML scene file; throws ParameterError "FILE:LINE: ..." on any problem.
Scene load_scene(const std::string& path);
/// Parses TOML text (`source` names it in messages).
Scene parse_scene(const std::string& text, const std::string& source);
/// Applies "key=value" (the value parsed by the key's type); throws ParameterError naming it.
void apply_setting(Scene& s, const std::string& assignment);
/// Range and consistency checks; `source` prefixes the messages.
void validate_scene(const Scene& s, const std::string& source);
/// Every key with its current value, in table order.
std::vector<std::pair<std::string, std::string>> scene_parameters(const Scene& s);

/// The Scene a run was made with, from its /parameters (scene_parameters' pairs, typed by the
/// key table): bed_density() and intruder_d() give the run's resolved values. ParameterError
/// naming `source` for an unknown key or a bad value.
Scene scene_from_parameters(const std::vector<std::pair<std::string, std::string>>& params, const std::string& source);

/// render.color_range as text: "auto" gives {NaN, NaN}, "[lo, hi]" or "lo,hi" (finite, lo < hi)
/// gives {lo, hi}; anything else is a ParameterError naming the key.
std::array<double, 2> color_range_from_text(const std::string& text);

struct RenderOptions;
/// The frame renderer's options as the scene's render.* keys give them; the colour range is
/// render.color_range's (NaN, NaN when auto).
RenderOptions render_options(const Scene& s);
/// The scene the run steps: the numerics keys folded into the ordinary ones (E of every material
/// x numerics.stiffness_scale, numerics.dt_fraction, time_rule, skin and law where given).
Scene run_scene(const Scene& s);

/// The built-in default scene: a quick experiment a new user runs in under a minute.
Scene quick_scene();

}  // namespace qs
