#pragma once
// Render targets turn frame snapshots into pixels.
//
// Design note: the simulator hands frames to a RenderTarget; which one is chosen at run time.
// NullRenderTarget is the no-op target, so a user who only wants data needs no GL at all. The
// OSMesa and EGL targets come with the renderer issue.

#include <cstdint>
#include <memory>
#include <string>

namespace qs {

class RenderTarget {
 public:
  virtual ~RenderTarget() = default;
  virtual std::string name() const = 0;
  /// Called once per frame interval with the frame's step and time.
  virtual void frame(std::int64_t step, double time) = 0;
  virtual std::int64_t frames() const = 0;
};

class NullRenderTarget final : public RenderTarget {
 public:
  std::string name() const override { return "none"; }
  void frame(std::int64_t, double) override { ++frames_; }
  std::int64_t frames() const override { return frames_; }

 private:
  std::int64_t frames_ = 0;
};

std::unique_ptr<RenderTarget> make_render_target(const std::string& kind);

}  // namespace qs
