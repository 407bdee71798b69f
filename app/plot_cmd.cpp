#include "app/plot_cmd.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>

#include "app/h5md.h"
#include "render/gl_context.h"
#include "render/plot.h"
#include "render/png.h"
#include "render/vector_out.h"
#include "sim/core.h"

namespace qs {

namespace {

using Params = std::vector<std::pair<std::string, std::string>>;

std::string param(const Params& p, const std::string& key) {
  for (const auto& [k, v] : p)
    if (k == key) return v;
  return {};
}

// zeta = d_i / d_p as the run resolved it (intruder.diameter may have been given instead)
std::string zeta_of(const Params& p) {
  const double di = std::atof(param(p, "resolved.intruder_diameter").c_str()),
               dp = std::atof(param(p, "bed.diameter").c_str());
  if (di > 0 && dp > 0) {
    char b[32];
    std::snprintf(b, sizeof b, "%.3g", di / dp);
    return b;
  }
  return param(p, "intruder.zeta");
}

// Keys that say where or how a run was written, not what was run.
bool describes_output(const std::string& key) {
  return key == "name" || key.rfind("output.", 0) == 0 || key.rfind("render.", 0) == 0 ||
         key.rfind("settle.cache", 0) == 0 || key == "run.threads";
}

std::string run_folder(const std::string& file) {
  namespace fs = std::filesystem;
  std::string f = fs::path(file).parent_path().filename().string();
  return f.empty() ? fs::path(file).stem().string() : f;
}

void write_picture(const std::vector<Axes>& panels, const std::string& out, const std::string& gl, int width,
                   int height, const PngText& text, std::string* backend) {
  PlotOptions po;
  po.width = width, po.height = height;
  const std::string format = image_format(out);
  if (format != "png") {
    const DrawList list = plot_draw_list(panels, po);
    write_file_atomically(out, format == "svg" ? to_svg(list) : to_pdf(list));
    if (backend) *backend = format + " writer";
    return;
  }
  plot_layout(panels, po);  // refuses bad input before a GL context is made
  auto ctx = make_gl_context(gl, width, height);
  const Image img = plot_panels(*ctx, panels, po);
  write_png(out, img, 6, text);
  if (backend) *backend = ctx->backend();
}

}  // namespace

std::vector<std::string> default_run_labels(const std::vector<Params>& params, const std::vector<std::string>& files) {
  std::vector<std::string> labels;
  for (std::size_t k = 0; k < params.size(); ++k) {
    const Params& p = params[k];
    std::string name = param(p, "name");
    if (name.empty()) name = run_folder(files[k]);
    const std::string psi = param(p, "intruder.psi"), zeta = zeta_of(p);
    labels.push_back(name + (psi.empty() ? "" : ", psi = " + psi) +
                     (zeta.empty() || zeta == "0" ? "" : ", zeta = " + zeta));
  }
  if (std::set<std::string>(labels.begin(), labels.end()).size() == labels.size()) return labels;
  // some runs share a label: name each by the keys whose values differ between the runs
  std::map<std::string, std::set<std::string>> values;
  std::set<std::string> keys;
  for (const Params& p : params)
    for (const auto& [key, v] : p) keys.insert(key);
  for (const std::string& key : keys) {
    if (describes_output(key)) continue;
    for (const Params& p : params) values[key].insert(param(p, key));
  }
  std::vector<std::string> differing;
  for (const auto& [key, vs] : values)
    if (vs.size() > 1) differing.push_back(key);
  for (std::size_t k = 0; k < params.size(); ++k) {
    std::string l;
    for (const std::string& key : differing) {
      if (key.rfind("resolved.", 0) == 0 && differing.size() > 1) continue;  // the given keys say it
      l += (l.empty() ? "" : ", ") + key + " = " + param(params[k], key);
    }
    labels[k] = l.empty() ? run_folder(files[k]) : l;
  }
  if (std::set<std::string>(labels.begin(), labels.end()).size() != labels.size()) {
    for (std::size_t k = 0; k < params.size(); ++k) labels[k] = files[k];  // the same runs: their paths
  }
  return labels;
}

int cmd_plot(const PlotCmdOptions& o) {
  namespace fs = std::filesystem;
  if (o.files.empty()) throw ParameterError("plot: no result files given");
  if (o.out.empty()) throw ParameterError("plot: no output file given");
  const std::string format = image_format(o.out);
  if (fs::exists(o.out) && !o.overwrite)
    throw ParameterError("output file " + o.out + " exists; refusing to overwrite it (give --overwrite)");
  if (!o.labels.empty() && o.labels.size() != o.files.size()) {
    throw ParameterError("plot: " + std::to_string(o.labels.size()) + " --label given for " +
                         std::to_string(o.files.size()) + " files; allowed: none or one per file, in order");
  }
  if (o.depth_unit != "mm" && o.depth_unit != "di")
    throw ParameterError("plot: --depth-unit = '" + o.depth_unit + "' is not allowed; allowed: mm, di");
  std::vector<Params> params;
  std::vector<std::vector<KinematicsSample>> samples;
  for (const std::string& file : o.files) {
    const H5mdReader rd(file);
    params.push_back(rd.meta().parameters);
    samples.push_back(rd.samples());
    if (samples.back().empty()) throw ParameterError(file + ": holds no kinematics samples to plot");
  }
  const std::vector<std::string> labels = o.labels.empty() ? default_run_labels(params, o.files) : o.labels;
  Axes depth, velocity;
  depth.title = "Depth";
  depth.xlabel = "t (s)";
  depth.ylabel = o.depth_unit == "mm" ? "depth (mm)" : "depth / d_i";
  depth.y_down = true;
  velocity.title = "Velocity";
  velocity.xlabel = "t (s)";
  velocity.ylabel = "velocity, downward (m/s)";  // down positive, as depth
  for (std::size_t k = 0; k < o.files.size(); ++k) {
    double scale = 1000.0;  // m -> mm
    if (o.depth_unit == "di") {
      const double di = std::atof(param(params[k], "resolved.intruder_diameter").c_str());
      if (!(di > 0)) throw ParameterError(o.files[k] + ": has no resolved.intruder_diameter for --depth-unit di");
      scale = 1.0 / di;
    }
    if (o.files.size() == 1) {  // one run: no legend box, so the titles name it
      depth.title = "Depth: " + labels[k];
      velocity.title = "Velocity: " + labels[k];
    }
    Series d{labels[k], {}, {}}, v{labels[k], {}, {}};
    for (const KinematicsSample& s : samples[k]) {
      d.x.push_back(s.time), d.y.push_back(s.depth * scale);
      v.x.push_back(s.time), v.y.push_back(s.velocity);
    }
    depth.series.push_back(std::move(d));
    velocity.series.push_back(std::move(v));
  }
  const fs::path parent = fs::path(o.out).parent_path();
  if (!parent.empty()) fs::create_directories(parent);
  std::string sources;
  for (const std::string& f : o.files) sources += (sources.empty() ? "" : "; ") + f;
  std::string backend;
  write_picture({depth, velocity}, o.out, o.gl, o.width, o.height,
                {{"Software", "quicksand plot"}, {"Source", sources}}, &backend);
  std::printf("wrote %s: depth and velocity vs time of %zu run%s (%s, %dx%d)\n", o.out.c_str(), o.files.size(),
              o.files.size() == 1 ? "" : "s", backend.c_str(), o.width, o.height);
  (void)format;
  return 0;
}

int cmd_plot(const std::vector<std::string>& files, const std::string& out, const std::string& gl, int width,
             int height) {
  PlotCmdOptions o;
  o.files = files, o.out = out, o.gl = gl, o.width = width, o.height = height;
  return cmd_plot(o);
}

void write_plot_png(const std::vector<Axes>& panels, const std::string& out, const std::string& gl, int width,
                    int height, const std::string& software) {
  write_picture(panels, out, gl, width, height, {{"Software", software}}, nullptr);
}

}  // namespace qs
