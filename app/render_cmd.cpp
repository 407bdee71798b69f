// `quicksand render`: the frames of a result file drawn again into a PNG sequence (no display
// needed), and the frame drawing `quicksand run` shares.
#include "app/render_cmd.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "app/cmd_util.h"
#include "app/commands.h"
#include "app/faults.h"
#include "app/scene.h"
#include "render/gl_build.h"
#include "render/png.h"
#include "sim/core.h"
#if QS_WITH_GL
#include "render/frame_renderer.h"
#include "render/gl_context.h"
#endif

namespace qs {

std::array<double, 2> run_color_range(const std::string& color_by, double lo, double hi,
                                      const std::vector<KinematicsSample>& samples) {
  if (!std::isnan(lo)) return {lo, hi};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (color_by != "speed" && color_by != "vy") return {nan, nan};
  double peak = 0;
  for (const auto& k : samples) peak = std::max(peak, std::abs(k.velocity));
  if (!(peak > 0)) peak = 1e-3;  // nothing moved: a 1 mm/s scale, every grain at its low end
  return color_by == "speed" ? std::array<double, 2>{0.0, peak} : std::array<double, 2>{-peak, peak};
}

std::vector<double> origin_heights(const H5mdReader& rd) {
  const Frame f0 = rd.frame(0);
  std::vector<double> y(f0.id.size(), 0.0);
  for (std::size_t k = 0; k < f0.id.size(); ++k)
    if (f0.id[k] < y.size()) y[f0.id[k]] = f0.y[k];
  return y;
}

#if QS_WITH_GL
std::int64_t render_frames(const H5mdReader& rd, const RenderOptions& ro, const std::string& gl,
                           const std::string& outdir, std::int64_t first, std::int64_t last, std::int64_t every,
                           std::int64_t index, std::string* backend, bool* interrupted) {
  namespace fs = std::filesystem;
  const RunMeta m = rd.meta();
  auto ctx = make_gl_context(gl, ro.width, ro.height);
  FrameRenderer fr(*ctx, ro, m.box_width, m.box_height);
  if (ro.color_by == "layer") fr.set_origin_heights(origin_heights(rd));
  const std::vector<double> tops = rd.box_tops();
  std::int64_t n = 0;
  for (std::int64_t k = first; k <= last; k += every) {
    if (stop_requested()) {  // SIGINT / SIGTERM: every PNG written so far is whole
      if (interrupted) *interrupted = true;
      break;
    }
    fr.set_box_height(tops.at(static_cast<std::size_t>(k)));
    const Image img = fr.render(rd.frame(k));
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06lld.png", static_cast<long long>(index + n++));
    write_png(
        (fs::path(outdir) / name).string(), img, 1,
        {{"Software", std::string("quicksand ") + kVersion}, {"Source", rd.path()}, {"Frame", std::to_string(k)}});
  }
  if (backend) *backend = ctx->backend();
  return n;
}
#endif

int cmd_render(const RenderCmdOptions& o) {
#if !QS_WITH_GL
  (void)o;
  no_gl("`quicksand render` draws pictures; rebuild with GL (-DQS_WITH_GL=ON, the default)");
#else
  namespace fs = std::filesystem;
  install_signal_handlers();
  const std::string file = run_file_of(o.file);  // an output folder: its run.h5
  const H5mdReader rd(file);
  const auto c = rd.counts();
  const std::string outdir = o.outdir.empty() ? (fs::path(file).parent_path() / "frames").string() : o.outdir;
  if (fs::exists(outdir) && !o.overwrite && !fs::is_empty(outdir))
    throw ParameterError("output folder " + outdir +
                         " exists and is not empty; refusing to overwrite (give --overwrite)");
  const std::int64_t last = o.last < 0 ? c.frames - 1 : std::min(o.last, c.frames - 1);
  if (o.first < 0 || o.every < 1) throw ParameterError("--first must be >= 0 and --every >= 1");
  RenderOptions ro;
  ro.width = o.width;
  ro.height = o.height;
  ro.color_by = o.color_by;
  ro.camera = o.camera;
  ro.zoom = o.zoom;
  ro.chain_threshold = o.chain_threshold;
  ro.chain_force = o.chain_force;
  ro.force_chains = !o.no_chains;
  ro.overlays = !o.no_overlays;
  const auto given = color_range_from_text(o.color_range);
  const auto range = run_color_range(o.color_by, given[0], given[1], rd.samples());
  ro.range_min = range[0];
  ro.range_max = range[1];
  check_render_options(ro);  // before the output folder is made
  fs::create_directories(outdir);
  const auto t0 = Clock::now();
  std::string backend;
  bool interrupted = false;
  const std::int64_t n = render_frames(rd, ro, o.gl, outdir, o.first, last, o.every, 0, &backend, &interrupted);
  const double wall = seconds_since(t0);
  std::printf("rendered %lld frames of %s into %s (%s, %dx%d): %.3g frames/s\n", static_cast<long long>(n),
              file.c_str(), outdir.c_str(), backend.c_str(), o.width, o.height, n / std::max(wall, 1e-9));
  if (interrupted) {
    std::printf("interrupted by %s: frames 0 .. %lld are written\n", signal_name().c_str(),
                static_cast<long long>(n) - 1);
    return interrupted_exit_code();
  }
  return 0;
#endif
}

}  // namespace qs
