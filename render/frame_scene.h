#pragma once
// The frame renderer's scene stage: turns a Frame (sim/frame.h) and the RenderOptions into a draw
// list (render/draw_list.h) of an image width x height, with no GL (the GL stage, GlDrawer in
// render/gl_draw.h, draws it; FrameRenderer in render/frame_renderer.h joins the two). Testable
// without a context: the discs, chains, labels and legends of a frame are plain data. The view,
// discs, chains and walls are in frame_scene.cpp, the overlays in frame_overlays.cpp.
//
// What is drawn, in this order (the batches of the draw list: "scene" (discs, then chains)
// and "walls", both clipped to the scene area, then "overlays"):
//   1. background kBackground;
//   2. discs: bed particles (material 0) at their true radius coloured
//      by RenderOptions::color_by through the colour map (colours computed on the CPU, one per
//      instance; the range: the options', else the bed's min and max; contacts 0 .. 6 and layer
//      0 .. 1 in every frame); wall-material particles (2) in kWallColor; the intruder (1) last: a
//      2 px kIntruderHalo halo, then kIntruderFill with a 2 px kIntruderRim rim;
//   3. force chains (above the discs): one quad per contact with ratio = |Fn| / F_ref >=
//      chain_threshold (select_chains, render_options.h). F_ref is RenderOptions::chain_force when
//      it is > 0 (a fixed scale in N: the same force gives the same width and colour in every frame,
//      so an animation's chains compare across frames), else <Fn> = the mean |Fn| of the frame's
//      particle-particle contacts (each frame relative to itself). Centre to centre, or centre to
//      the contact point on a wall (floor (x, 0), left (0, y), right (W, y); wall index 0, 1, 2);
//      width clamp(ratio, 0.2, 3) * chain_width * (mean bed radius), colour chain_color(ratio),
//      1 px smooth edges;
//   4. the container: floor y = 0 and side walls x = 0, x = W as kWallColor bars outside the box
//      (the top is open);
//   5. overlays (optional), in bands around the scene that the scene never covers: the time stamp
//      "t = 0.1234 s" (top left; with the follow camera ", depth 12.3 mm", the intruder's depth),
//      RenderOptions::caption (top, centred, if it fits), the field name (top right), a colour bar
//      with its min and max (right; for layer two swatches "odd", "even" instead), a scale bar of 1, 2 or 5 x 10^k m
//      closest to 1/5 of the view width, labelled ("1 cm") (bottom left), and with force chains the chain legend
//      (bottom band, right-aligned, at least one text height right of the scale bar's label; chain_legend,
//      render_options.h): sample segments at ratios 0.5, 1, 2, 3 in their chain colour and the width those chains have
//      in this view (all narrowed by one factor if the widest would not fit the band), each labelled with what it
//      means: "|Fn|/<Fn>  -0.5 -1 -2 -3  (<Fn> = 1.39 N)" per frame, or with a fixed scale the forces "|Fn| (N)  -1 -2
//      -4 -6  (<Fn> = 1.39 N)" (chain_force = 2 N; forces carry the SI prefix that keeps them in [1, 1000): mN, uN,
//      ...); the frame's <Fn> in both. A compact form without the title
//      ("-0.5 -1 -2 -3 x <Fn> (1.39 N)", "-1 -2 -4 -6 N
//      (<Fn> = 1.39 N)") when the full one does not fit, none when neither does (last_chain_legend()
//      says where it went). Text is DejaVu Sans baked by Font.
//
// World to pixel: the same scale in x and y, y up in the world = up in the image. camera "bed"
// letterboxes the whole box (walls included) into the scene area; "follow" centres the intruder
// and spans box_width / zoom across the scene area.
//
//
// Deterministic: the same frame gives the same list.

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "render/colormap.h"
#include "render/draw_list.h"
#include "render/render_options.h"
#include "sim/frame.h"

namespace qs {

class Font;

inline constexpr Rgb kBackground{246, 246, 246};
inline constexpr Rgb kFlatColor{90, 130, 190};  // bed discs with color_by = "flat"
// The intruder: magenta (in no colour map here and not in the chains' red-yellow ramp), a dark
// rim and a white halo 2 px wide outside it.
inline constexpr Rgb kIntruderFill{225, 40, 200};
inline constexpr Rgb kIntruderRim{70, 0, 60};
inline constexpr Rgb kIntruderHalo{255, 255, 255};
/// color_by = contacts: the range 0 .. 6 (the most near-equal discs one disc touches in a plane),
/// the same in every frame, unless the options give one.
inline constexpr double kContactsRangeMax = 6.0;
inline constexpr Rgb kWallColor{128, 128, 128};
inline constexpr Rgb kTextColor{25, 25, 25};

/// Where a scene put the chain legend (pixels, y down): its box {x0, y0, x1, y1} and each sample
/// segment's {x0, y0, x1, y1} (continuous), in the order of kChainLegendRatios; all 0 when none was
/// drawn (no chains, no overlays, or no room in the band).
struct ChainLegendLayout {
  std::array<int, 4> box{};
  std::array<std::array<double, 4>, kChainLegendRatios.size()> samples{};
  bool compact = false;  // the compact form (no title, "x <Fn> = ..." / "N, <Fn> = ..." at the end)
};

/// The bands around the scene area that hold the overlays, pixels, for an image `height` tall
/// (they depend on the height only): font_px the text height, then top, bottom, right (the colour
/// bar and its labels), left.
struct OverlayBands {
  float font_px;
  int top, bottom, right, left;
};
OverlayBands overlay_bands(int height);
/// The walls' thickness, pixels.
int wall_thickness_px(int width, int height);
/// A chain's width, pixels, at ratio = |Fn| / F_ref (r_mean_px: the mean bed radius in pixels):
/// clamp(ratio, 0.2, 3) chain_width r_mean_px; the chains and the legend's samples both use it.
double chain_width_px(double ratio, double chain_width, double r_mean_px);

/// Resolves width = 0 ("auto", the default of render.width): with the bed camera the image takes
/// the box's aspect at opt.height, so the bed fills the scene area and the colour bar and legends
/// sit right beside it (a narrow bed is a narrow picture, not a strip in a wide frame), at least
/// 14.5 text heights wide (the top band's texts) and at most 3 x height; with the follow camera
/// 16:9. Even (H.264). Any width > 0 is kept.
RenderOptions fitted_size(const RenderOptions& opt, double box_width, double box_height);

class FrameScene {
 public:
  /// Checks the options (check_render_options, width resolved: fitted_size; box_width, box_height > 0), loads the
  /// colour map and, with overlays, the font (ParameterError naming the file); ParameterError when the image is too
  /// small for the walls (and the overlays).
  FrameScene(const RenderOptions& opt, double box_width, double box_height);

  /// The draw list of the frame. Throws ParameterError for an inconsistent frame (array sizes),
  /// and for color_by = layer without the release height of every particle.
  DrawList build(const Frame& f);

  /// The pixel position (x right, y down, continuous) of world point (x, y) in the last build
  /// (before any: the bed camera's, or the box centre).
  std::array<double, 2> to_pixel(double x, double y) const { return {ox_ + x * scale_, oy_ - y * scale_}; }
  /// Pixels per metre.
  double scale() const { return scale_; }
  /// The colour range used by the last build (the field's min and max, or the options').
  std::array<double, 2> last_range() const { return {lo_, hi_}; }
  const RenderOptions& options() const { return opt_; }
  /// The scene area of the image, pixels {x0, y0, x1, y1} (x0 <= x < x1); the overlays are outside it.
  std::array<int, 4> scene_area() const { return {sx0_, sy0_, sx0_ + sw_, sy0_ + sh_}; }
  const ChainLegendLayout& last_chain_legend() const { return legend_; }
  /// For color_by = "layer": every particle's height at release (frame 0), by id, m. Particles
  /// are striped by the horizontal layer of the bed they started in, 4 mean diameters thick.
  void set_origin_heights(std::vector<double> y_by_id) { origin_y_ = std::move(y_by_id); }
  /// The box height (m) the bed camera frames from the next build on: the run file's box top of
  /// the frame (app/h5md.h box_top), so every particle of the frame is in the picture. > 0.
  void set_box_height(double h);

 private:
  struct Indexed;
  void setup_view(const Frame& f);
  std::vector<double> color_field(const Indexed& p) const;
  double fit_range(const Indexed& p, const std::vector<double>& field);
  void add_discs(const Indexed& p, const std::vector<double>& field, std::vector<Disc>& discs) const;
  std::vector<double> lithostatic_forces(const Indexed& p, double r_mean) const;
  void add_chains(const Indexed& p, double r_mean, std::vector<Segment>& chains) const;
  void add_walls(std::vector<Segment>& walls) const;
  void add_overlays(const Frame& f, double r_mean, DrawBatch& ov);

  std::vector<double> origin_y_;
  RenderOptions opt_;
  double box_w_, box_h_;
  Colormap cmap_;
  std::shared_ptr<const Font> font_;
  // layout, pixels
  int wall_px_ = 3;
  int sx0_ = 0, sy0_ = 0, sw_ = 0, sh_ = 0;  // the scene area
  double scale_ = 1, ox_ = 0, oy_ = 0;
  double lo_ = 0, hi_ = 1;
  ChainLegendLayout legend_;
};

}  // namespace qs
