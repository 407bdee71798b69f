#include "app/plot_cmd.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "app/h5md.h"
#include "render/gl_context.h"
#include "render/plot.h"
#include "render/png.h"
#include "sim/core.h"

namespace qs {

int cmd_plot(const std::vector<std::string>& files, const std::string& out, const std::string& gl, int width,
             int height) {
  namespace fs = std::filesystem;
  if (files.empty()) throw ParameterError("plot: no result files given");
  if (out.empty()) throw ParameterError("plot: no output file given");
  if (fs::exists(out)) throw ParameterError("output file " + out + " exists; refusing to overwrite it");
  Axes depth, velocity;
  depth.title = "Depth";
  depth.xlabel = "t (s)";
  depth.ylabel = "depth (mm)";
  depth.y_down = true;
  velocity.title = "Velocity";
  velocity.xlabel = "t (s)";
  velocity.ylabel = "velocity, downward (m/s)";  // down positive, as depth
  for (const std::string& file : files) {
    const H5mdReader rd(file);
    const RunMeta m = rd.meta();
    const std::vector<KinematicsSample> samples = rd.samples();
    if (samples.empty()) throw ParameterError(file + ": holds no kinematics samples to plot");
    std::string name = m.parameter("name");
    if (name.empty()) name = fs::path(file).parent_path().filename().string();
    if (name.empty()) name = fs::path(file).stem().string();
    const std::string psi = m.parameter("intruder.psi");
    // zeta = d_i / d_p as the run resolved it (intruder.diameter may have been given instead)
    std::string zeta = m.parameter("intruder.zeta");
    const double di = std::atof(m.parameter("resolved.intruder_diameter").c_str()),
                 dp = std::atof(m.parameter("bed.diameter").c_str());
    if (di > 0 && dp > 0) {
      char b[32];
      std::snprintf(b, sizeof b, "%.3g", di / dp);
      zeta = b;
    }
    const std::string label =
        name + (psi.empty() ? "" : ", psi = " + psi) + (zeta.empty() || zeta == "0" ? "" : ", zeta = " + zeta);
    if (files.size() == 1) {  // one run: no legend box, so the titles name it
      depth.title = "Depth: " + label;
      velocity.title = "Velocity: " + label;
    }
    Series d{label, {}, {}}, v{label, {}, {}};
    d.x.reserve(samples.size()), d.y.reserve(samples.size());
    v.x.reserve(samples.size()), v.y.reserve(samples.size());
    for (const KinematicsSample& s : samples) {
      d.x.push_back(s.time), d.y.push_back(s.depth * 1000.0);
      v.x.push_back(s.time), v.y.push_back(s.velocity);
    }
    depth.series.push_back(std::move(d));
    velocity.series.push_back(std::move(v));
  }
  PlotOptions po;
  po.width = width, po.height = height;
  plot_layout({depth, velocity}, po);  // refuses bad input before a GL context is made
  auto ctx = make_gl_context(gl, width, height);
  const Image img = plot_panels(*ctx, {depth, velocity}, po);
  const fs::path parent = fs::path(out).parent_path();
  if (!parent.empty()) fs::create_directories(parent);
  std::string sources;
  for (const std::string& f : files) sources += (sources.empty() ? "" : "; ") + f;
  write_png(out, img, 6, {{"Software", "quicksand plot"}, {"Source", sources}});
  std::printf("wrote %s: depth and velocity vs time of %zu run%s (%s, %dx%d)\n", out.c_str(), files.size(),
              files.size() == 1 ? "" : "s", ctx->backend().c_str(), width, height);
  return 0;
}

void write_plot_png(const std::vector<Axes>& panels, const std::string& out, const std::string& gl, int width,
                    int height, const std::string& software) {
  PlotOptions po;
  po.width = width, po.height = height;
  plot_layout(panels, po);
  auto ctx = make_gl_context(gl, width, height);
  const Image img = plot_panels(*ctx, panels, po);
  write_png(out, img, 6, {{"Software", software}});
}

}  // namespace qs
