#pragma once
// Estimates before heavy work: the time steps, step counts, memory and wall time a scene will
// take, from the simulator's own step rule on a few probe particles (so a step above the
// stability limit is refused here, before anything runs), with the refusals that follow from them.
//
// Design note: the wall time is steps x particles / kParticleStepsPerSecond, the single-thread
// rate measured on the paper-size runs (README, 1.4e7 .. 2.4e7 particle-steps/s; the low end is
// taken). The memory is kBytesPerParticle per particle (the bench measures about 0.9 KiB on the
// 8k bed; 1 KiB is taken) plus the render queue (8 frames of the width the renderer will choose). Sedimentation is
// counted at its cap settle.max_time (it usually settles sooner); a cached bed is counted as free.

#include <cstdint>
#include <string>

#include "app/scene.h"

namespace qs {

inline constexpr double kParticleStepsPerSecond = 1.4e7;
inline constexpr double kBytesPerParticle = 1024;
inline constexpr double kWeekSeconds = 7 * 24 * 3600.0;

struct WorkEstimate {
  double dt_settle = 0, dt_run = 0;  // s
  std::int64_t settle_steps = 0;     // at most (0: the bed is cached)
  std::int64_t reequilibrate_steps = 0;
  std::int64_t run_steps = 0;    // at most (run.max_time)
  std::int64_t check_steps = 0;  // settle.check_interval in steps
  std::int64_t particles = 0;
  double memory_bytes = 0;
  double wall_seconds = 0;
  /// "estimate: at most N steps of sedimentation (dt = ..), ..., ~M MiB, <= T wall"
  std::string text() const;
};

/// Probes the step rule (throws ParameterError for a step above the stability limit, naming
/// the keys), and refuses settle.check_interval below kMinCheckSteps steps. `run` = the
/// experiment follows the bed preparation.
WorkEstimate estimate_work(const Scene& s, bool run, const std::string& source);

inline constexpr std::int64_t kMinCheckSteps = 10;

/// The picture width (pixels) the renderer will use: render.width, or with 0 (auto) the width
/// fitted_size (render/frame_scene.h) gives the bed's aspect, on its depth estimated from the count.
int estimated_render_width(const Scene& s);

/// Refuses (ParameterError, with the figures) what cannot fit the machine's memory, and
/// beyond a week of estimated wall time unless `force`.
void check_work(const WorkEstimate& e, bool force);

}  // namespace qs
