#pragma once
// Live rendering during a run: frames go through a bounded queue to a render thread that owns
// the GL context (a context is bound to its thread), draws each frame and writes it as
// frame_NNNNNN.png. The simulation does not wait on drawing or PNG encoding unless the queue is
// full; then it waits (frames are never dropped) and the waits are counted and reported.
// In a build without GL (-DQS_WITH_GL=OFF) app/no_gl.cpp replaces render_sink.cpp: the constructor
// throws the no-GL GlError (render/gl_build.h).

#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <string>
#include <thread>

#include "app/experiment.h"
#include "render/render_options.h"

namespace qs {

class RenderSink final : public RunSink {
 public:
  /// Creates the GL context on the render thread and fails here (GlError) if it cannot.
  RenderSink(const RenderOptions& opt, const std::string& gl_backend, double box_width, double box_height,
             const std::string& outdir, std::int64_t first_index, std::vector<double> origin_y = {},
             std::size_t capacity = 4);
  ~RenderSink() override;
  void sample(const KinematicsSample&) override {}
  void frame(const Frame& f) override;
  void flush() override {}
  /// Waits for the queue to drain and the thread to end; rethrows a render-thread error.
  void close();
  std::int64_t frames_rendered() const { return rendered_; }
  std::int64_t waits() const { return waits_; }
  double render_seconds() const { return seconds_; }

 private:
  void loop(RenderOptions opt, std::string backend, double w, double h);
  std::string outdir_;
  std::size_t capacity_;
  std::deque<Frame> queue_;
  std::mutex m_;
  std::condition_variable cv_;
  bool done_ = false, ready_ = false;
  std::exception_ptr error_;
  std::thread thread_;
  std::int64_t next_index_, rendered_ = 0, waits_ = 0;
  std::vector<double> origin_y_;  // release heights by id (color_by = layer); empty: from the first frame
  double seconds_ = 0;
  double box_top_;  // the box top so far (m), as the run file records it (box_top, app/h5md.h)
};

/// Forwards everything to two sinks (the HDF5 writer and the renderer).
class TeeSink final : public RunSink {
 public:
  TeeSink(RunSink* a, RunSink* b) : a_(a), b_(b) {}
  void sample(const KinematicsSample& s) override {
    if (a_) a_->sample(s);
    if (b_) b_->sample(s);
  }
  void frame(const Frame& f) override {
    if (a_) a_->frame(f);
    if (b_) b_->frame(f);
  }
  void flush() override {
    if (a_) a_->flush();
    if (b_) b_->flush();
  }

 private:
  RunSink *a_, *b_;
};

}  // namespace qs
