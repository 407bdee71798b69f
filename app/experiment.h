#pragma once
// The intruder experiment: release at rest on the settled bed, step, sample, stop, classify.
//
// Design note: the runner owns the World and the schedule; everything it produces goes to a
// RunSink (the HDF5 writer, later the renderer), which only reads. Sampling, frames and
// checkpoints are scheduled in whole steps, so a resumed run meets the same steps as an
// uninterrupted one. A checkpoint holds the World's full State plus the runner's, so resuming
// continues bitwise; output never feeds back into the physics.

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "app/bed_prep.h"
#include "app/scene.h"
#include "sim/frame.h"
#include "sim/regime.h"
#include "sim/state_hash.h"
#include "sim/world.h"

namespace qs {

class RunSink {
 public:
  virtual ~RunSink() = default;
  virtual void sample(const KinematicsSample& s) = 0;
  virtual void frame(const Frame& f) = 0;
  /// Called at checkpoints and every output.flush_interval of wall time.
  virtual void flush() = 0;
};

struct ExperimentResult {
  RegimeResult regime;
  bool arrested = false, reached_bottom = false, time_limit = false, interrupted = false;
  std::int64_t steps = 0;
  double time = 0;          // s simulated since release
  double wall_seconds = 0;  // of the stepping
  double dt = 0;
  double z_surface = 0;  // m, free-surface height z_s at the centre
  double release_y = 0;  // m, intruder centre at release
  double bed_depth = 0;  // m, z_s - floor: the depth at which the intruder touches the floor
  std::vector<KinematicsSample> samples;
  StageTimes stages;
  std::uint64_t state_hash = 0;  // FNV-1a over the final World state (for bitwise comparisons)
  // non-empty: the run ended at the floor impact, on this overlap failure within
  // the floor zone (sim/regime.h, floor_zone: reached_bottom is then true)
  std::string floor_impact;
};

/// What the floor-impact decision looks at (Experiment::run): the failure's kind, the intruder's gap
/// to the floor, and where the failing particle is relative to the intruder's centre.
struct FloorImpactCheck {
  std::string kind;             // NumericalFailure::kind
  double gap = 0;               // m, intruder surface to floor
  double grain = 0;             // m, the bed's largest grain d_p (1 + spread)
  double radius = 0;            // m, intruder radius R
  bool is_intruder = false;     // the failing particle is the intruder itself
  double dx = 0, dy = 0;        // m, failing particle centre minus intruder centre
  double dt = 0, dt_limit = 0;  // s, the step and its stability limit
};

/// An overlap failure is the floor impact (the run ends as having reached the floor) only when:
/// kind == "overlap", gap < floor_zone(grain, radius), dt <= dt_limit (a step above its limit is a numerical
/// failure wherever it shows), and the failing particle is the intruder or a grain below its centre
/// (dy < 0) at most radius + grain off its axis (|dx|). The 8k map's impacts all had |dx| <= 5.2 mm.
bool is_floor_impact(const FloorImpactCheck& c);

struct ExperimentOptions {
  RunSink* sink = nullptr;                                                         // may be null: no output
  std::string checkpoint_path;                                                     // empty: no checkpoints
  const std::atomic<bool>* stop = nullptr;                                         // set by Ctrl-C: end cleanly
  std::function<void(const std::string&)> log;                                     // lines for the user
  std::function<void(const ExperimentResult&, const KinematicsSample&)> progress;  // at every sample
  std::int64_t stop_after_steps = -1;  // for tests: end (as if interrupted) after this many steps
};

class Experiment {
 public:
  /// A fresh experiment: the bed at the scene's density, the intruder touching its surface.
  Experiment(const Scene& s, const PreparedBed& bed);
  /// Continues the experiment whose checkpoint is at `path` (written by a run of the same scene).
  static Experiment from_checkpoint(const Scene& s, const std::string& path);

  ExperimentResult run(const ExperimentOptions& o);

  const World<2, double>& world() const { return world_; }
  std::uint32_t intruder_id() const { return intruder_; }
  double release_y() const { return y0_; }
  std::int64_t frames_written() const { return frames_; }
  std::int64_t samples_written() const { return static_cast<std::int64_t>(samples_.size()); }
  std::int64_t sample_every() const { return sample_every_; }
  std::int64_t frame_every() const { return frame_every_; }
  /// Output counts at the last checkpoint (a resumed run truncates its files to these).
  /// Writes the whole state (the World's and the runner's) to `path`, as the run's checkpoints do.
  void save_checkpoint(const std::string& path) const;
  std::int64_t checkpoint_frames() const { return ck_frames_; }
  std::int64_t checkpoint_samples() const { return ck_samples_; }
  std::int64_t checkpoint_contacts() const { return ck_contacts_; }

 private:
  /// The runner's own saved state (the World saves its own), listed once for the checkpoint.
  template <class Self, class V>
  static void visit_runner_state(Self& e, V& v) {
    v("runner.intruder", e.intruder_);
    v("runner.y0", e.y0_);
    v("runner.samples", e.samples_);
    v("runner.frames", e.frames_);
    v("runner.contacts_written", e.contacts_written_);
    v("runner.moved", e.moved_);
    v("runner.arrested", e.arrested_);
    v("runner.bottom", e.bottom_);
    v("runner.below_since", e.below_since_);
    v("runner.bottom_time", e.bottom_time_);
  }
  Experiment(const Scene& s, World<2, double>&& w);
  KinematicsSample sample_now() const;
  Frame frame_now(const KinematicsSample& k) const;
  void schedule();

  Scene scene_;
  World<2, double> world_;
  std::uint32_t intruder_ = 0;
  double y0_ = 0, R_ = 0, mass_ = 0;
  std::int64_t sample_every_ = 1, frame_every_ = 1, checkpoint_every_ = 0;
  // runner state (checkpointed)
  std::vector<KinematicsSample> samples_;
  std::int64_t frames_ = 0, contacts_written_ = 0;
  bool moved_ = false, arrested_ = false, bottom_ = false;
  // below_since_: the time since which every sample was slower than arrest_speed (-1: the last was
  // not). Informative only since the window rule (at_rest) decides the arrest; kept in the
  // checkpoint so earlier checkpoints load.
  double below_since_ = -1, bottom_time_ = -1;
  bool started_ = false;  // the release frame and sample are written
  std::int64_t ck_frames_ = 0, ck_samples_ = 0, ck_contacts_ = 0;
};

}  // namespace qs
