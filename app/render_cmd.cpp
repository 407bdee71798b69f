// `quicksand render`: the frames of a result file drawn again into a PNG sequence (no display
// needed), and the frame drawing `quicksand run` shares.
#include "app/render_cmd.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <vector>

#include "app/cmd_util.h"
#include "app/commands.h"
#include "app/faults.h"
#include "app/scene.h"
#include "render/frame_scene.h"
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

std::string frame_file_name(std::int64_t index) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%06lld.png", static_cast<long long>(index));
  return name;
}

std::string run_caption(const RunMeta& m) {
  const auto num = [&](const std::string& key) {
    const std::string v = m.parameter(key);
    return v.empty() ? std::numeric_limits<double>::quiet_NaN() : std::strtod(v.c_str(), nullptr);
  };
  return picture_caption(m.parameter("name"), num("intruder.material.rho") / num("resolved.bed_density"),
                         num("resolved.intruder_diameter") / num("bed.diameter"));
}

bool have_ffmpeg() { return std::system("command -v ffmpeg > /dev/null 2>&1") == 0; }

namespace {
std::string shell_quote(const std::string& s) {
  std::string q(1, '\'');
  for (char c : s) {
    if (c == '\'')
      q.append("'\\''");
    else
      q.push_back(c);
  }
  q.push_back('\'');
  return q;
}
}  // namespace

bool encode_mp4(const std::string& frames_dir, const std::vector<std::int64_t>& frames, int fps,
                const std::string& mp4) {
  namespace fs = std::filesystem;
  if (frames.empty()) return false;
  bool consecutive = true;
  for (std::size_t k = 1; k < frames.size(); ++k) consecutive = consecutive && frames[k] == frames[k - 1] + 1;
  std::string input;
  if (consecutive) {  // the image2 demuxer from the first index, exactly as many frames
    input = "-framerate " + std::to_string(fps) + " -start_number " + std::to_string(frames.front()) + " -i " +
            shell_quote("frame_%06d.png") + " -frames:v " + std::to_string(frames.size());
  } else {  // gaps (--every): exactly these files, one after the other, through the concat protocol
    std::string list = "concat:";
    for (std::size_t k = 0; k < frames.size(); ++k) {
      if (k) list.push_back('|');
      list.append(frame_file_name(frames[k]));
    }
    if (list.size() > 100000)
      throw ParameterError("--mp4 with --every: " + std::to_string(frames.size()) +
                           " frames are too many for one ffmpeg argument; render them consecutively (--every 1)");
    input = "-f image2pipe -c:v png -framerate " + std::to_string(fps) + " -i " + shell_quote(list);
  }
  const std::string cmd = "cd " + shell_quote(frames_dir) + " && ffmpeg -y -nostdin -loglevel error " + input +
                          " -vf 'pad=ceil(iw/2)*2:ceil(ih/2)*2' -c:v libx264 -pix_fmt yuv420p -movflags +faststart " +
                          shell_quote(fs::absolute(mp4).string());
  return std::system(cmd.c_str()) == 0;
}

#if QS_WITH_GL
std::int64_t render_frames(const H5mdReader& rd, const RenderOptions& opt, const std::string& gl,
                           const std::string& outdir, std::int64_t first, std::int64_t last, std::int64_t every,
                           std::string* backend, bool* interrupted) {
  namespace fs = std::filesystem;
  const RunMeta m = rd.meta();
  const RenderOptions ro = fitted_size(opt, m.box_width, m.box_height);  // width 0: the bed's aspect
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
    ++n;
    write_png(
        (fs::path(outdir) / frame_file_name(k)).string(), img, 1,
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
  ro.chain_scale = o.chain_scale;
  ro.force_chains = !o.no_chains;
  ro.overlays = !o.no_overlays;
  {
    const RunMeta m = rd.meta();
    ro.bed_density = std::strtod(m.parameter("resolved.bed_density").c_str(), nullptr);
    ro.caption = run_caption(m);
    ro = fitted_size(ro, m.box_width, m.box_height);  // width 0: the bed's aspect
  }
  const auto given = color_range_from_text(o.color_range);
  const auto range = run_color_range(o.color_by, given[0], given[1], rd.samples());
  ro.range_min = range[0];
  ro.range_max = range[1];
  check_render_options(ro);  // before the output folder is made
  const std::string mp4 = o.mp4_file.empty() ? (fs::path(outdir) / "movie.mp4").string() : o.mp4_file;
  if (o.mp4) {
    if (!have_ffmpeg())
      throw ParameterError(
          "--mp4 needs ffmpeg, which is not installed (apt-get install ffmpeg, or ./setup.sh "
          "--clients); without --mp4 the PNG frames are written");
    if (fs::exists(mp4) && !o.overwrite)
      throw ParameterError("--mp4: " + mp4 + " exists; refusing to overwrite (give --overwrite)");
    if (o.fps < 1 || o.fps > 240) throw ParameterError("--fps " + std::to_string(o.fps) + ": allowed 1 .. 240");
  }
  fs::create_directories(outdir);
  const auto t0 = Clock::now();
  std::string backend;
  bool interrupted = false;
  const std::int64_t n = render_frames(rd, ro, o.gl, outdir, o.first, last, o.every, &backend, &interrupted);
  const double wall = seconds_since(t0);
  std::printf("rendered %lld frames of %s into %s (%s, %dx%d): %.3g frames/s\n", static_cast<long long>(n),
              file.c_str(), outdir.c_str(), backend.c_str(), ro.width, ro.height, n / std::max(wall, 1e-9));
  if (interrupted) {
    std::printf("interrupted by %s: %lld frames from frame %lld on are written, no MP4\n", signal_name().c_str(),
                static_cast<long long>(n), static_cast<long long>(o.first));
    return interrupted_exit_code();
  }
  if (o.mp4) {
    std::vector<std::int64_t> frames;
    for (std::int64_t k = o.first; k <= last; k += o.every) frames.push_back(k);
    if (!encode_mp4(outdir, frames, o.fps, mp4)) {
      std::fprintf(stderr, "quicksand: error: ffmpeg failed to write %s (the PNG frames are complete)\n", mp4.c_str());
      return 1;
    }
    std::printf("wrote %s: %zu frames at %d frames/s\n", mp4.c_str(), frames.size(), o.fps);
  }
  return 0;
#endif
}

}  // namespace qs
