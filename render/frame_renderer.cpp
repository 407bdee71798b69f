#include "render/frame_renderer.h"

#include <string>

#include "render/gl_context.h"
#include "sim/core.h"

namespace qs {

namespace {
const RenderOptions& checked(const RenderOptions& o, const GlContext& ctx) {
  check_render_options(o);
  if (ctx.width() != o.width || ctx.height() != o.height) {
    throw ParameterError("render options width x height = " + std::to_string(o.width) + "x" + std::to_string(o.height) +
                         " must equal the GL context's framebuffer " + std::to_string(ctx.width()) + "x" +
                         std::to_string(ctx.height()));
  }
  return o;
}
}  // namespace

FrameRenderer::FrameRenderer(GlContext& ctx, const RenderOptions& opt, double box_width, double box_height)
    : scene_(checked(opt, ctx), box_width, box_height), gl_(ctx, "frame renderer") {}

}  // namespace qs
