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
//   3. force chains (above the discs): one quad per contact with |Fn| / <Fn> >= chain_threshold,
//      <Fn> = the mean |Fn| of the frame's particle-particle contacts; centre to centre, or centre to
//      the contact point on a wall (floor (x, 0), left (0, y), right (W, y); wall index 0, 1, 2);
//      width clamp(|Fn|/<Fn>, 0.2, 3) * chain_width * (mean bed radius), colour chain_color(ratio),
//      1 px smooth edges;
//   4. the container: floor y = 0 and side walls x = 0, x = W as kWallColor bars outside the box
//      (the top is open);
//   5. overlays (optional), in bands around the scene that the scene never covers: the time stamp
//      "t = 0.1234 s" (top left), the field name (top right), a colour bar with its min and max
//      (right), a scale bar of 1, 2 or 5 x 10^k m closest to 1/5 of the view width, labelled ("1 cm")
//      (bottom left). Text is DejaVu Sans baked by Font, drawn as textured quads (GL_R8 atlas).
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
#include "sim/frame.h"

namespace qs {

struct RenderOptions {
  int width = 1280, height = 720;  // pixels, 1 .. 16384; must equal the GL context's size
  std::string color_by = "speed";  // speed | vy | contacts | layer (depth of origin) | flat
  std::string colormap = "viridis";
  double range_min = std::numeric_limits<double>::quiet_NaN();  // NaN: the field's min over the bed particles
  double range_max = std::numeric_limits<double>::quiet_NaN();  // NaN: the field's max
  bool force_chains = true;
  double chain_threshold = 0.0;  // draw contacts with |Fn| / <Fn> >= threshold (>= 0)
  double chain_width = 0.35;     // width at |Fn| = <Fn>, in mean bed radii (> 0)
  std::string camera = "bed";    // bed | follow
  double zoom = 4.0;             // follow: the view spans box width / zoom (> 0)
  bool overlays = true;          // time stamp, scale bar, colour bar
  std::string font = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";  // read only with overlays
};

using Rgb = std::array<std::uint8_t, 3>;
inline constexpr Rgb kBackground{246, 246, 246};
inline constexpr Rgb kFlatColor{90, 130, 190};  // bed discs with color_by = "flat"
inline constexpr Rgb kIntruderFill{240, 90, 30};
inline constexpr Rgb kIntruderRim{140, 40, 10};
inline constexpr Rgb kWallColor{128, 128, 128};
inline constexpr Rgb kTextColor{25, 25, 25};

/// The force-chain colour at ratio = |Fn| / <Fn>: dark red (120, 0, 0) at <= 0.2, through red
/// (230, 40, 0) at 1.6, to yellow (255, 225, 50) at >= 3, linear in between.
Rgb chain_color(double ratio);

/// Throws ParameterError naming the option, its value and the allowed values.
void check_render_options(const RenderOptions& opt);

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
  /// For color_by = "layer": every particle's height at release (frame 0), by id, m. Particles
  /// are striped by the horizontal layer of the bed they started in, 4 mean diameters thick.
  void set_origin_heights(std::vector<double> y_by_id) { origin_y_ = std::move(y_by_id); }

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
  // GL objects
  unsigned prog_disc_ = 0, prog_seg_ = 0, prog_text_ = 0;
  int u_disc_vp_ = -1, u_seg_vp_ = -1, u_text_vp_ = -1, u_text_atlas_ = -1;
  Layer discs_, chains_, walls_, rects_, glyphs_;
  unsigned atlas_tex_ = 0;
};

}  // namespace qs
