// `quicksand compare-experiments`; see compare_cmd.h.
#include "app/compare_cmd.h"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <vector>

#include "app/cmd_util.h"
#include "app/plot_cmd.h"
#include "render/bundled.h"
#include "sim/core.h"
#include "sim/model/fit.h"
#include "sim/model/penetration.h"

namespace qs {
namespace fs = std::filesystem;
using model::Params;

namespace {

std::string g(double v, int digits = 4) { return format_number(v, digits); }

}  // namespace

int cmd_compare_experiments(const CompareOptions& o) {
  const std::string dir = o.data.empty() ? bundled_path("assets/experiments") : o.data;
  if (!fs::is_directory(dir)) throw ParameterError("compare-experiments: no data folder " + dir);
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".toml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw ParameterError("compare-experiments: no *.toml data sets in " + dir);
  check_plot(o.plot);
  const std::string out = o.out.empty() ? "experiments.png" : o.out;
  if (o.plot) prepare_output(out, o.overwrite);

  Axes za, ca;
  za.title = "Final depth vs intruder mass";
  za.xlabel = "intruder mass (g)";
  za.ylabel = "depth (m)";
  ca.title = "Measured / model (Eq. 8, C_D from each set's force law)";
  ca.xlabel = "intruder mass (g)";
  ca.ylabel = "depth / model";
  std::printf("quicksand compare-experiments: %zu data set%s from %s\n", files.size(), files.size() == 1 ? "" : "s",
              dir.c_str());
  int set_index = 0;
  for (const fs::path& file : files) {
    toml::table t;
    try {
      t = toml::parse_file(file.string());
    } catch (const toml::parse_error& e) {
      throw ParameterError(file.string() + ": " + std::string(e.description()));
    }
    auto num = [&](const char* key) {
      const auto v = t.at_path(key).value<double>();
      if (!v) throw ParameterError(file.string() + ": missing number '" + key + "'");
      return *v;
    };
    auto text = [&](const char* key) { return t.at_path(key).value_or<std::string>(""); };
    Params base;
    base.d_i = num("intruder.diameter");
    const double rho_b = num("bed.bulk_density");
    base.eps = 1 - num("bed.packing_fraction");
    base.rho_p = rho_b / (1 - base.eps);
    base.D = num("bed.container_size");
    base.mu_w = t.at_path("bed.wall_friction").value_or(base.mu_w);
    base.K = t.at_path("bed.janssen_K").value_or(base.K);
    const double k_lin = num("force_law.k");  // N/m, F = k z at shallow depth
    const double k_sig = t.at_path("force_law.k_sigma").value_or(0.0);
    base.k = t.at_path("force_law.drag").value_or(0.0);  // kg/m
    // Eq. 10's linear law F = C_D pi d_i^2 rho_b g z  ->  C_D = k / (pi d_i^2 rho_b g)
    const double A = std::numbers::pi * base.d_i * base.d_i;
    base.C_D = k_lin / (A * rho_b * base.g);
    const double cd_sig = k_sig / (A * rho_b * base.g);
    std::printf("\n%s\n  %s\n  %s\n", text("name").c_str(), text("reference").c_str(), text("what").c_str());
    std::printf("  d_i = %s m, rho_b = %s kg/m^3, eps = %s, D = %s m, mu_w K = %s (%s)\n", g(base.d_i).c_str(),
                g(rho_b).c_str(), g(base.eps, 3).c_str(), g(base.D).c_str(), g(base.mu_w * base.K).c_str(),
                text("bed.janssen_note").empty() ? "project defaults" : text("bed.janssen_note").c_str());
    std::printf("  force law k = %s N/m -> C_D = k / (pi d_i^2 rho_b g) = %s +- %s%s\n", g(k_lin).c_str(),
                g(base.C_D).c_str(), g(cd_sig, 2).c_str(), base.k > 0 ? (", drag " + g(base.k) + " kg/m").c_str() : "");
    const toml::array* pts = t["point"].as_array();
    if (!pts || pts->empty()) throw ParameterError(file.string() + ": no [[point]] entries (mass, depth)");
    std::vector<model::ZmaxPoint> zp;
    Series meas{text("short"), {}, {}}, m8{text("short") + " Eq. 8", {}, {}}, ratio{text("short"), {}, {}};
    meas.markers = true, ratio.markers = true;
    meas.color = m8.color = ratio.color = set_index;
    std::printf("  %10s %10s %12s %12s %12s %s\n", "mass (g)", "depth (m)", "Eq. 10 (m)", "Eq. 8 (m)", "with drag (m)",
                "note");
    for (const auto& node : *pts) {
      const toml::table* pt = node.as_table();
      if (!pt) throw ParameterError(file.string() + ": a [[point]] is not a table");
      const auto mass = (*pt)["mass"].value<double>();
      const auto depth = (*pt)["depth"].value<double>();
      if (!mass || !depth || !(*mass > 0) || !(*depth > 0))
        throw ParameterError(file.string() + ": every [[point]] needs mass > 0 (kg) and depth > 0 (m)");
      Params p = base;
      p.rho_i = *mass / (std::numbers::pi * p.d_i * p.d_i * p.d_i / 6);
      Params p0 = p;
      p0.k = 0;
      const model::Arrest a = model::z_max_eq8(p0);
      const auto zd = model::z_max_drag(p);
      std::printf("  %10s %10s %12s %12s %12s %s\n", g(1000 * *mass).c_str(), g(*depth).c_str(),
                  g(model::z_max_eq10(p0)).c_str(), a.arrests ? g(a.z_max).c_str() : "no arrest",
                  zd ? g(*zd).c_str() : "no arrest", (*pt)["note"].value_or<std::string>("").c_str());
      meas.x.push_back(1000 * *mass), meas.y.push_back(*depth);
      if (a.arrests) ratio.x.push_back(1000 * *mass), ratio.y.push_back(*depth / a.z_max);
      zp.push_back({p0, *depth, text("short")});
    }
    const model::FitResult f = model::fit_zmax(zp);
    std::printf("  C_D fitted to the depths (Eq. 8): %s +- %s (rms %s %%)\n", g(f.C_D).c_str(),
                std::isnan(f.sigma_C_D) ? "n/a" : g(f.sigma_C_D, 2).c_str(), g(100 * f.rms, 3).c_str());
    const double mlo = *std::min_element(meas.x.begin(), meas.x.end()),
                 mhi = *std::max_element(meas.x.begin(), meas.x.end());
    for (int i = 0; i <= 100; ++i) {
      const double mg = 0.5 * mlo + (1.2 * mhi - 0.5 * mlo) * i / 100;
      Params p = base;
      p.k = 0;
      p.rho_i = mg / 1000 / (std::numbers::pi * p.d_i * p.d_i * p.d_i / 6);
      const model::Arrest a = model::z_max_eq8(p);
      if (a.arrests) m8.x.push_back(mg), m8.y.push_back(a.z_max);
    }
    Series m10{text("short") + " Eq. 10", {}, {}};
    m10.color = set_index + 4;
    for (int i = 0; i <= 1; ++i) {  // a straight line: Z = 2 m g / k
      const double mg = i == 0 ? 0.5 * mlo : 1.2 * mhi;
      Params p = base;
      p.rho_i = mg / 1000 / (std::numbers::pi * p.d_i * p.d_i * p.d_i / 6);
      m10.x.push_back(mg), m10.y.push_back(model::z_max_eq10(p));
    }
    za.series.push_back(meas);
    if (!m8.x.empty()) za.series.push_back(m8);
    za.series.push_back(m10);
    if (!ratio.x.empty()) ca.series.push_back(ratio);
    ++set_index;
  }
  if (!o.plot) return 0;
  double xmax = 0;
  for (const auto& s : ca.series) xmax = std::max(xmax, *std::max_element(s.x.begin(), s.x.end()));
  ca.series.push_back({"1", {0, 1.2 * xmax}, {1, 1}});
  ca.series.back().color = 7;
  write_plot_png({za, ca}, out, o.gl, o.width, o.height, "quicksand compare-experiments");
  std::printf("\nwrote %s\n", out.c_str());
  return 0;
}

}  // namespace qs
