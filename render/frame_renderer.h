#pragma once
// The frame renderer: draws a Frame (sim/frame.h) off-screen with OpenGL 3.3 core into an RGB
// Image (row 0 at the top).
//
// What is drawn, in this order (one instanced draw call per kind, quads from gl_VertexID):
//   1. background kBackground;
//   2. discs (GLSL signed distance to the circle edge, alpha = clamp(0.5 - d_px, 0, 1): a 1 px
//      coverage ramp, no multisampling): bed particles (material 0) at their true radius coloured
//      by RenderOptions::color_by through the colour map (colours computed on the CPU, one per
//      instance); wall-material particles (2) in kWallColor; the intruder (1) last, kIntruderFill
//      with a 2 px kIntruderRim rim;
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
//      "t = 0.1234 s" (top left), the field name (top right), a colour bar with its min and max
//      (right), a scale bar of 1, 2 or 5 x 10^k m closest to 1/5 of the view width, labelled ("1 cm")
//      (bottom left), and with force chains the chain legend (bottom band, right-aligned, at least
//      one text height right of the scale bar's label; chain_legend, render_options.h): sample
//      segments at ratios 0.5, 1, 2, 3 in their chain colour and the width those chains have in this
//      view (all narrowed by one factor if the widest would not fit the band), each labelled with
//      what it means: "|Fn|/<Fn>  -0.5 -1 -2 -3  (<Fn> = 1.39 N)" per frame, or with a fixed scale
//      the forces "|Fn| (N)  -1 -2 -4 -6  (<Fn> = 1.39 N)" (chain_force = 2 N; forces carry the SI
//      prefix that keeps them in [1, 1000): mN, uN, ...); the frame's <Fn> in both. A compact form without the title
//      ("-0.5 -1 -2 -3 x <Fn> (1.39 N)", "-1 -2 -4 -6 N
//      (<Fn> = 1.39 N)") when the full one does not fit, none when neither does (last_chain_legend()
//      says where it went). Text is DejaVu Sans baked by Font, drawn as textured quads (GL_R8 atlas).
// Blending is premultiplied alpha (ONE, ONE_MINUS_SRC_ALPHA) onto an opaque background.
//
// World to pixel: the same scale in x and y, y up in the world = up in the image. camera "bed"
// letterboxes the whole box (walls included) into the scene area; "follow" centres the intruder
// and spans box_width / zoom across the scene area.
//
// The GL context must be current on the calling thread's (it is made current by render()) and its
// framebuffer must be width x height. Deterministic: the same frame gives byte-identical images
// (llvmpipe; see gl_context.h on LP_NUM_THREADS).

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "render/colormap.h"
#include "render/font.h"
#include "render/gl_context.h"
#include "render/png.h"
#include "render/render_options.h"
#include "sim/frame.h"

namespace qs {

inline constexpr Rgb kBackground{246, 246, 246};
inline constexpr Rgb kFlatColor{90, 130, 190};  // bed discs with color_by = "flat"
inline constexpr Rgb kIntruderFill{240, 90, 30};
inline constexpr Rgb kIntruderRim{140, 40, 10};
inline constexpr Rgb kWallColor{128, 128, 128};
inline constexpr Rgb kTextColor{25, 25, 25};

// RenderOptions, chain_color, check_render_options, select_chains, chain_legend: render/render_options.h

class FrameRenderer {
 public:
  /// Checks the options (check_render_options; box_width, box_height > 0; the context's size),
  /// loads the colour map and, with overlays, the font (ParameterError naming the file), compiles
  /// the shaders (GlError). Makes ctx current. ctx must outlive the renderer.
  FrameRenderer(GlContext& ctx, const RenderOptions& opt, double box_width, double box_height);
  ~FrameRenderer();
  FrameRenderer(const FrameRenderer&) = delete;
  FrameRenderer& operator=(const FrameRenderer&) = delete;

  /// Draws the frame and reads it back: an RGB Image, width x height, row 0 at the top. Throws
  /// ParameterError for an inconsistent frame (array sizes), GlError if GL reports an error.
  Image render(const Frame& f);

  /// The pixel position (x right, y down, continuous: pixel (i, j) covers [i, i+1) x [j, j+1)) of
  /// world point (x, y) in the last render (before any: the bed camera's, or the box centre).
  std::array<double, 2> to_pixel(double x, double y) const { return {ox_ + x * scale_, oy_ - y * scale_}; }
  /// Pixels per metre.
  double scale() const { return scale_; }
  /// The colour range used by the last render (the field's min and max, or the options').
  std::array<double, 2> last_range() const { return {lo_, hi_}; }
  const RenderOptions& options() const { return opt_; }
  /// The scene area of the image, pixels {x0, y0, x1, y1} (x0 <= x < x1); the overlays are outside it.
  std::array<int, 4> scene_area() const { return {sx0_, sy0_, sx0_ + sw_, sy0_ + sh_}; }
  /// Where the last render drew the chain legend (pixels, y down): its box {x0, y0, x1, y1} and each
  /// sample segment's {x0, y0, x1, y1} (continuous), in the order of kChainLegendRatios; all 0 when
  /// none was drawn (no chains, no overlays, or no room in the band).
  struct LegendLayout {
    std::array<int, 4> box{};
    std::array<std::array<double, 4>, kChainLegendRatios.size()> samples{};
    bool compact = false;  // the compact form (no title, "x <Fn> = ..." / "N, <Fn> = ..." at the end)
  };
  const LegendLayout& last_chain_legend() const { return legend_; }
  /// For color_by = "layer": every particle's height at release (frame 0), by id, m. Particles
  /// are striped by the horizontal layer of the bed they started in, 4 mean diameters thick.
  void set_origin_heights(std::vector<double> y_by_id) { origin_y_ = std::move(y_by_id); }
  /// The box height (m) the bed camera frames from the next render on: the run file's box top of
  /// the frame (app/h5md.h box_top), so every particle of the frame is in the picture. > 0.
  void set_box_height(double h);

 private:
  struct Layer {
    unsigned vao = 0, vbo = 0;
  };
  void setup_view(const Frame& f);
  void upload(const Layer& l, const void* data, std::size_t bytes);

  GlContext& ctx_;
  std::vector<double> origin_y_;
  RenderOptions opt_;
  double box_w_, box_h_;
  Colormap cmap_;
  std::optional<Font> font_;
  // layout, pixels
  int wall_px_ = 3;
  int sx0_ = 0, sy0_ = 0, sw_ = 0, sh_ = 0;  // the scene area
  double scale_ = 1, ox_ = 0, oy_ = 0;
  double lo_ = 0, hi_ = 1;
  LegendLayout legend_;
  // GL objects
  unsigned prog_disc_ = 0, prog_seg_ = 0, prog_text_ = 0;
  int u_disc_vp_ = -1, u_seg_vp_ = -1, u_text_vp_ = -1, u_text_atlas_ = -1;
  Layer discs_, chains_, walls_, rects_, glyphs_;
  unsigned atlas_tex_ = 0;
};

}  // namespace qs
