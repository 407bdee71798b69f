#pragma once
// The GL stage: draws any DrawList (render/draw_list.h) into a GL context and reads the image back.
// The scene stages (render/frame_scene.h, render/plot.h) decide what is drawn; this file only how.
//
// One instanced draw call per primitive kind and batch, quads from gl_VertexID (GLSL 330 core):
// discs by their signed distance to the edge (alpha = clamp(0.5 - d_px, 0, 1), a 1 px coverage
// ramp, no multisampling, a rim of the given width), segments as quads with a 1 px ramp across
// (feather 1) or hard edges (feather 0), colour bars as one hard-edged rectangle per pixel row
// (drawn with the batch's segments, after them), texts as textured glyph quads from the font's
// 8-bit atlas (GL_R8, uploaded once per font). Blending is premultiplied alpha (ONE,
// ONE_MINUS_SRC_ALPHA) onto the opaque background; a batch's clip is a scissor rectangle.
// Deterministic: the same list gives byte-identical images (llvmpipe; see gl_context.h).

#include <memory>
#include <string>

#include "render/draw_list.h"
#include "render/png.h"

namespace qs {

class GlContext;
class Font;

class GlDrawer {
 public:
  /// Compiles the shaders and makes the vertex arrays in ctx (made current). owner names the
  /// drawer in errors ("frame renderer: GL error ..."). GlError on failure. ctx must outlive it.
  GlDrawer(GlContext& ctx, std::string owner);
  ~GlDrawer();
  GlDrawer(const GlDrawer&) = delete;
  GlDrawer& operator=(const GlDrawer&) = delete;

  /// Draws the list and reads it back: RGB, row 0 at the top. ParameterError if the list's size is
  /// not the context's; GlError if GL reports an error.
  Image draw(const DrawList& list);

 private:
  struct Layer {
    unsigned vao = 0, vbo = 0;
  };
  void upload(const Layer& l, const void* data, std::size_t bytes) const;
  void use_font(const std::shared_ptr<const Font>& font);

  GlContext& ctx_;
  std::string owner_;
  unsigned prog_disc_ = 0, prog_seg_ = 0, prog_text_ = 0;
  int u_disc_vp_ = -1, u_seg_vp_ = -1, u_text_vp_ = -1, u_text_atlas_ = -1;
  Layer discs_, segs_, glyphs_;
  unsigned atlas_tex_ = 0;
  std::shared_ptr<const Font> atlas_font_;  // the font whose atlas is in atlas_tex_
};

}  // namespace qs
