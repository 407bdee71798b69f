#include "render/render_target.h"

#include <stdexcept>

#include "sim/core.h"

namespace qs {

std::unique_ptr<RenderTarget> make_render_target(const std::string& kind) {
  if (kind == "none") return std::make_unique<NullRenderTarget>();
  throw ParameterError("render target '" + kind + "' is not available in this build; allowed: none");
}

}  // namespace qs
