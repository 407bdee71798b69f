#pragma once
// The frame renderer: draws a Frame (sim/frame.h) off-screen with OpenGL 3.3 core into an RGB
// Image (row 0 at the top), in two stages: FrameScene (render/frame_scene.h, no GL) turns the
// frame and the options into a draw list (what is drawn, where, in which colour: documented
// there), GlDrawer (render/gl_draw.h) draws the list into the context's framebuffer and reads it
// back.
//
// The GL context must be current on the calling thread's (it is made current by render()) and its
// framebuffer must be width x height. Deterministic: the same frame gives byte-identical images
// (llvmpipe; see gl_context.h on LP_NUM_THREADS).

#include <array>
#include <vector>

#include "render/frame_scene.h"
#include "render/gl_draw.h"
#include "render/png.h"
#include "render/render_options.h"
#include "sim/frame.h"

namespace qs {

class GlContext;

// RenderOptions, chain_color, check_render_options, select_chains, chain_legend: render/render_options.h

class FrameRenderer {
 public:
  /// Checks the options (check_render_options; box_width, box_height > 0; the context's size),
  /// loads the colour map and, with overlays, the font (ParameterError naming the file), compiles
  /// the shaders (GlError). Makes ctx current. ctx must outlive the renderer.
  FrameRenderer(GlContext& ctx, const RenderOptions& opt, double box_width, double box_height);

  /// Draws the frame and reads it back: an RGB Image, width x height, row 0 at the top. Throws
  /// ParameterError for an inconsistent frame (array sizes), GlError if GL reports an error.
  Image render(const Frame& f) { return gl_.draw(scene_.build(f)); }

  /// The scene stage (layout, colour range, chain legend of the last render).
  const FrameScene& scene() const { return scene_; }
  std::array<double, 2> to_pixel(double x, double y) const { return scene_.to_pixel(x, y); }
  double scale() const { return scene_.scale(); }
  std::array<double, 2> last_range() const { return scene_.last_range(); }
  const RenderOptions& options() const { return scene_.options(); }
  std::array<int, 4> scene_area() const { return scene_.scene_area(); }
  using LegendLayout = ChainLegendLayout;
  const LegendLayout& last_chain_legend() const { return scene_.last_chain_legend(); }
  void set_origin_heights(std::vector<double> y_by_id) { scene_.set_origin_heights(std::move(y_by_id)); }
  void set_box_height(double h) { scene_.set_box_height(h); }

 private:
  FrameScene scene_;
  GlDrawer gl_;
};

}  // namespace qs
