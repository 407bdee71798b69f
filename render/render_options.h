#pragma once
// What the frame renderer (render/frame_renderer.h) is asked to draw, and the parts of its rules
// that need no GL: the option checks, the force-chain colour ramp, which contacts are drawn as
// chains at which ratio, and what the chain legend says. Compiled in every build (also with
// -DQS_WITH_GL=OFF), so scenes and commands can be checked without GL, and these rules are tested
// without a context.

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "sim/frame.h"
#include "sim/ranges.h"

namespace qs {

struct RenderOptions {
  int width = 1280, height = 720;  // pixels, 1 .. 16384 (width 0: auto, fitted_size); must equal the GL context's size
  std::string color_by = "speed";  // speed | vy | contacts | layer (depth of origin) | flat
  std::string colormap = "viridis";
  double range_min = std::numeric_limits<double>::quiet_NaN();  // NaN: the field's min over the bed particles
  double range_max = std::numeric_limits<double>::quiet_NaN();  // NaN: the field's max
  bool force_chains = true;
  double chain_threshold = 0.0;  // draw contacts with |Fn| / F_ref >= threshold (>= 0)
  double chain_force = 0.0;      // F_ref, N: > 0 a fixed scale (the same in every frame); 0: <Fn> of each frame
  // mean: F_ref = <Fn> of the frame (or chain_force when > 0); fixed: F_ref = chain_force (> 0 needed);
  // lithostatic: F_ref = F_lith(z) = sigma_b g max(z, d_p) d_p, the weight a contact at depth z
  // below the bed's surface bears (sigma_b: the bed's mass per unit area of the plane, kg/m^2,
  // from the frame's bed particles and bed_density; g = 9.81 m/s^2; d_p the mean bed diameter),
  // so the excess around the intruder stands out over the static load
  std::string chain_scale = "mean";
  double bed_density = 0;      // kg/m^3, the bed particles' material density rho_p (lithostatic needs it); 0 = unknown
  double chain_width = 0.35;   // width at |Fn| = F_ref, in mean bed radii (> 0)
  std::string camera = "bed";  // bed | follow
  double zoom = 4.0;           // follow: the view spans box width / zoom (> 0)
  bool overlays = true;        // time stamp, scale bar, colour bar, chain legend
  std::string caption;         // overlays: a line in the top band, e.g. "quick, psi = 10, zeta = 2"
  std::string font = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";  // read only with overlays
};

/// The largest image side, pixels: the off-screen GL contexts' limit (render/gl_context.h), and
/// so of the frame renderer's, the plots' and the scene's render.width and render.height.
inline constexpr int kMaxImageSize = 16384;
/// The smallest frame height, pixels (check_render_options and the scene's render.height): below
/// it the walls and the bands around the scene leave no picture.
inline constexpr int kMinImageHeight = 16;

/// Allowed ranges of the numeric options, declared once: check_render_options checks them and
/// the scene key table (app/scene_keys.cpp) refers to them for the render.* keys that feed them.
namespace render_ranges {
inline constexpr Range zoom = above(0, "zoom");
inline constexpr Range chain_threshold = at_least(0, "chain_threshold");
inline constexpr Range chain_force = at_least(0, "chain_force", "N");  // 0: <Fn> of each frame
inline constexpr Range chain_width = above(0, "chain_width");
inline constexpr Range bed_density = at_least(0, "bed_density", "kg/m^3");  // 0: unknown
}  // namespace render_ranges

/// The chain threshold of a run's pictures and of `quicksand render` (render.chain_threshold): only
/// the strong network, |Fn| >= 1.5 F_ref, is drawn (at rest about a quarter of the contacts of the
/// quick scene), so a bed at rest is not hatched over by every weak contact.
inline constexpr double kDefaultChainThreshold = 1.5;

/// g of the lithostatic chain scale, m/s^2: the simulation's gravity (sim/world.h, World's default).
inline constexpr double kLithostaticGravity = 9.81;

using Rgb = std::array<std::uint8_t, 3>;

/// The force-chain colour at ratio = |Fn| / F_ref: dark red (120, 0, 0) at <= 0.2, through red
/// (230, 40, 0) at 1.6, to yellow (255, 225, 50) at >= 3, linear in between.
Rgb chain_color(double ratio);

/// The caption of a run's pictures: "name, psi = 10, zeta = 2" (psi = rho_i / rho_p, zeta = d_i / d_p, "%.3g").
std::string picture_caption(const std::string& name, double psi, double zeta);

/// Throws ParameterError naming the option, its value and the allowed values.
void check_render_options(const RenderOptions& opt);

/// <Fn>: the mean |Fn| of the particle-particle contacts; of all contacts when there are only wall
/// contacts; 0 without contacts.
double mean_normal_force(const std::vector<FrameContact>& contacts);

/// F_ref, the force a chain ratio of 1 stands for: chain_force when > 0, else mean_normal_force.
double chain_reference_force(const std::vector<FrameContact>& contacts, double chain_force);

/// A contact drawn as a force chain: its index in the frame's contacts and ratio = |Fn| / F_ref.
struct ChainPick {
  std::size_t contact;
  double ratio;
};

/// The contacts drawn as chains (if opt.force_chains), in order: ratio >= opt.chain_threshold and
/// ratio > 0, with F_ref = chain_reference_force(contacts, opt.chain_force), or with chain_scale =
/// lithostatic the per-contact F_lith(z) from lith_force (N, one per contact; ParameterError if missing).
/// None when F_ref is 0. (The renderer then skips those whose particles or wall it cannot find,
/// and those out of view.)
std::vector<ChainPick> select_chains(const std::vector<FrameContact>& contacts, const RenderOptions& opt,
                                     const std::vector<double>* lith_force = nullptr);

/// The sample ratios the chain legend shows.
inline constexpr std::array<double, 4> kChainLegendRatios{0.5, 1.0, 2.0, 3.0};

/// What the chain legend says. Per-frame scale (chain_force = 0): title "|Fn|/<Fn>", labels "0.5",
/// "1", "2", "3", compact_tail "x <Fn> (1.39 N)". Fixed scale: title "|Fn| (N)", labels the forces
/// ratio * chain_force ("%.3g"), compact_tail "N (<Fn> = 1.39 N)". Both: mean "<Fn> = 1.39 N", the
/// frame's mean (mean_normal_force, "%.3g"). Forces are in N with the SI prefix (n, u, m, k, M)
/// that puts the value in [1, 1000): the mean's own, the labels' that of the largest label (2e-4 N:
/// "|Fn| (uN)", "100", "200", "400", "600"; 0.5 N: "|Fn| (N)", "0.25", "0.5", "1", "1.5"). The full form is title,
/// samples, "(" mean ")"; the compact one (for narrow images) samples and compact_tail.
struct ChainLegend {
  std::string title;
  std::array<std::string, kChainLegendRatios.size()> labels;
  std::string mean;
  std::string compact_tail;
};
/// With lithostatic: title "|Fn|/F_lith(z)", labels 0.5 .. 3, compact_tail "x F_lith(z)".
ChainLegend chain_legend(double chain_force, double mean_fn, bool lithostatic = false);

}  // namespace qs
