#pragma once
// Drawing the frames of a result file, shared by `quicksand render` and `quicksand run` (which
// redraws its frames with one colour range at the end).

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "app/h5md.h"
#include "render/render_options.h"

namespace qs {

/// The colour range of a run's pictures: `lo, hi` when given (render.color_range); when auto, for
/// speed and vy one range for the whole run from its kinematics (0 .. the intruder's peak |v|, or
/// -peak .. peak), so one colour is one speed in every frame; NaN, NaN (each frame's own) otherwise.
std::array<double, 2> run_color_range(const std::string& color_by, double lo, double hi,
                                      const std::vector<KinematicsSample>& samples);

/// Every particle's height in frame 0 (the release), by id: the origin layer of the "layer" colouring.
std::vector<double> origin_heights(const H5mdReader& rd);

/// "frame_000042.png": the file of frame 42 (its index in the run file, whatever was rendered).
std::string frame_file_name(std::int64_t index);

/// The caption of a run file's pictures (picture_caption: name, psi, zeta), from its parameters.
std::string run_caption(const RunMeta& m);

/// Whether ffmpeg is on PATH.
bool have_ffmpeg();

/// Encodes frames_dir/frame_NNNNNN.png of the given frame indices (ascending) into `mp4` at fps:
/// H.264, yuv420p (odd sizes padded to even), -movflags +faststart (the index before the data, so
/// a player starts before the file is whole). Consecutive indices through the image2 demuxer from
/// the first one (-start_number, -frames:v), others (--every) through the concat protocol with
/// exactly those files. ffmpeg's errors go to stderr; false when it failed.
bool encode_mp4(const std::string& frames_dir, const std::vector<std::int64_t>& frames, int fps,
                const std::string& mp4);

#if QS_WITH_GL
/// Draws frames first..last (every `every`) of `rd` into outdir/frame_NNNNNN.png, each named by its
/// frame index (frame_file_name); returns how many. Stops early on SIGINT / SIGTERM (sets *interrupted) with every PNG
/// written so far whole; *backend names the GL backend used.
std::int64_t render_frames(const H5mdReader& rd, const RenderOptions& ro, const std::string& gl,
                           const std::string& outdir, std::int64_t first, std::int64_t last, std::int64_t every,
                           std::string* backend, bool* interrupted = nullptr);
#endif

}  // namespace qs
