#include "app/render_sink.h"

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "app/h5md.h"
#include "render/frame_renderer.h"
#include "render/frame_scene.h"
#include "render/gl_context.h"
#include "render/png.h"

namespace qs {

RenderSink::RenderSink(const RenderOptions& opt, const std::string& gl_backend, double box_width, double box_height,
                       const std::string& outdir, std::int64_t first_index, std::vector<double> origin_y,
                       std::size_t capacity)
    : outdir_(outdir),
      capacity_(std::max<std::size_t>(1, capacity)),
      next_index_(first_index),
      origin_y_(std::move(origin_y)),
      box_top_(box_height) {
  const RenderOptions fitted = fitted_size(opt, box_width, box_height);  // width 0: the bed's aspect
  check_render_options(fitted);
  thread_ = std::thread(&RenderSink::loop, this, fitted, gl_backend, box_width, box_height);
  // wait until the context exists (or failed), so a missing backend is reported before the run
  std::unique_lock<std::mutex> lk(m_);
  cv_.wait(lk, [&] { return ready_; });
  if (error_) {
    lk.unlock();
    thread_.join();
    std::rethrow_exception(error_);
  }
}

RenderSink::~RenderSink() {
  try {
    close();
  } catch (...) {
  }
}

void RenderSink::frame(const Frame& f) {
  std::unique_lock<std::mutex> lk(m_);
  if (error_) std::rethrow_exception(error_);
  if (queue_.size() >= capacity_) {
    ++waits_;  // the simulation waits for the renderer rather than dropping a frame
    cv_.wait(lk, [&] { return queue_.size() < capacity_ || error_; });
    if (error_) std::rethrow_exception(error_);
  }
  queue_.push_back(f);
  cv_.notify_all();
}

void RenderSink::close() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard<std::mutex> lk(m_);
    done_ = true;
  }
  cv_.notify_all();
  thread_.join();
  if (error_) std::rethrow_exception(error_);
}

void RenderSink::loop(RenderOptions opt, std::string backend, double w, double h) {
  std::unique_ptr<GlContext> ctx;
  std::unique_ptr<FrameRenderer> fr;
  try {
    ctx = make_gl_context(backend, opt.width, opt.height);
    fr = std::make_unique<FrameRenderer>(*ctx, opt, w, h);
    if (!origin_y_.empty()) fr->set_origin_heights(origin_y_);
  } catch (...) {
    std::lock_guard<std::mutex> lk(m_);
    error_ = std::current_exception();
    ready_ = true;
    cv_.notify_all();
    return;
  }
  {
    std::lock_guard<std::mutex> lk(m_);
    ready_ = true;
  }
  cv_.notify_all();
  for (;;) {
    Frame f;
    {
      std::unique_lock<std::mutex> lk(m_);
      cv_.wait(lk, [&] { return !queue_.empty() || done_; });
      if (queue_.empty()) return;  // done and drained
      f = std::move(queue_.front());
      queue_.pop_front();
    }
    cv_.notify_all();
    try {
      const auto t0 = std::chrono::steady_clock::now();
      if (origin_y_.empty()) {  // the release frame: where every particle started
        origin_y_.assign(f.id.size(), 0.0);
        for (std::size_t k = 0; k < f.id.size(); ++k)
          if (f.id[k] < origin_y_.size()) origin_y_[f.id[k]] = f.y[k];
        fr->set_origin_heights(origin_y_);
      }
      box_top_ = box_top(box_top_, f);
      fr->set_box_height(box_top_);
      const Image img = fr->render(f);
      if (rendered_ == 0) std::filesystem::create_directories(outdir_);  // with the first picture
      char name[32];
      std::snprintf(name, sizeof name, "frame_%06lld.png", static_cast<long long>(next_index_++));
      write_png((std::filesystem::path(outdir_) / name).string(), img, 1,
                {{"Software", "quicksand"}, {"Step", std::to_string(f.step)}, {"Time", std::to_string(f.time)}});
      seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      ++rendered_;
    } catch (...) {
      std::lock_guard<std::mutex> lk(m_);
      error_ = std::current_exception();
      cv_.notify_all();
      return;
    }
  }
}

}  // namespace qs
