#include "render/render_options.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "sim/core.h"

namespace qs {

namespace {

std::string fmt3(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

// The SI prefix for a force: the largest of n, u, m, -, k, M not above v once v is rounded to the
// 3 digits it is printed with (so 999.7 mN is "1 N", not "1e+03 mN"); n below, none for 0.
struct Prefix {
  double scale;
  const char* name;
};
Prefix force_prefix(double v) {
  static constexpr Prefix kPrefixes[] = {{1e6, "M"}, {1e3, "k"}, {1.0, ""}, {1e-3, "m"}, {1e-6, "u"}, {1e-9, "n"}};
  if (!(v > 0)) return {1.0, ""};
  const double v3 = std::strtod(fmt3(v).c_str(), nullptr);
  for (const Prefix& p : kPrefixes) {
    if (v3 >= p.scale) return p;
  }
  return kPrefixes[5];
}

std::string force_text(double v) {
  const Prefix p = force_prefix(v);
  return fmt3(v / p.scale) + " " + p.name + "N";
}

}  // namespace

Rgb chain_color(double ratio) {
  const double u = std::clamp((ratio - 0.2) / 2.8, 0.0, 1.0);
  constexpr std::array<double, 3> a{120, 0, 0}, b{230, 40, 0}, c{255, 225, 50};
  Rgb out{};
  for (int k = 0; k < 3; ++k) {
    const double v = u < 0.5 ? a[k] + (b[k] - a[k]) * (u / 0.5) : b[k] + (c[k] - b[k]) * ((u - 0.5) / 0.5);
    out[k] = static_cast<std::uint8_t>(std::lround(v));
  }
  return out;
}

std::string picture_caption(const std::string& name, double psi, double zeta) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "psi = %.3g, zeta = %.3g", psi, zeta);
  return name.empty() ? std::string(buf) : name + ", " + buf;
}

void check_render_options(const RenderOptions& o) {
  const auto bad = [](const std::string& name, const std::string& value, const std::string& allowed) {
    throw ParameterError("render option " + name + " = " + value + " is not allowed; allowed: " + allowed);
  };
  const std::string sizes = "1 .. " + std::to_string(kMaxImageSize);
  if (o.width < 0 || o.width > kMaxImageSize)
    bad("width", std::to_string(o.width), sizes + ", or 0 (auto: fitted_size)");
  if (o.height < kMinImageHeight || o.height > kMaxImageSize)
    bad("height", std::to_string(o.height), std::to_string(kMinImageHeight) + " .. " + std::to_string(kMaxImageSize));
  if (o.color_by != "speed" && o.color_by != "vy" && o.color_by != "contacts" && o.color_by != "layer" &&
      o.color_by != "flat") {
    bad("color_by", "'" + o.color_by + "'", "speed, vy, contacts, layer, flat");
  }
  if ((!std::isnan(o.range_min) || !std::isnan(o.range_max)) && (o.color_by == "layer" || o.color_by == "flat")) {
    std::string range = "[";  // appended: GCC 12 warns falsely (-Wrestrict) on "[" + ...
    range += format_number(o.range_min);
    range += ", ";
    range += format_number(o.range_max);
    range += "] with color_by = ";
    range += o.color_by;
    bad("color range", range,
        "a range with speed, vy or contacts (layer is two categories, flat one colour), or none (auto)");
  }
  if (o.camera != "bed" && o.camera != "follow") bad("camera", "'" + o.camera + "'", "bed, follow");
  const auto in = [&](const char* name, double v, const Range& r, const std::string& note = "") {
    if (!r.contains(v)) bad(name, format_number(v), r.text() + note);
  };
  in("zoom", o.zoom, render_ranges::zoom);
  in("chain_threshold", o.chain_threshold, render_ranges::chain_threshold);
  in("chain_force", o.chain_force, render_ranges::chain_force, "; > 0 a fixed scale, 0 the mean <Fn> of each frame");
  if (o.chain_scale != "mean" && o.chain_scale != "fixed" && o.chain_scale != "lithostatic")
    bad("chain_scale", "'" + o.chain_scale + "'", "mean, fixed, lithostatic");
  if (o.chain_scale == "fixed" && !(o.chain_force > 0))
    bad("chain_scale", "'fixed' with chain_force = 0", "fixed with chain_force > 0 (N), or mean, lithostatic");
  if (o.chain_scale == "lithostatic" && o.chain_force > 0)
    bad("chain_scale", "'lithostatic' with chain_force = " + format_number(o.chain_force),
        "lithostatic with chain_force = 0, or fixed");
  in("bed_density", o.bed_density, render_ranges::bed_density, "; 0 = unknown");
  if (o.chain_scale == "lithostatic" && !(o.bed_density > 0))
    bad("chain_scale", "'lithostatic' without the bed particles' density",
        "lithostatic with bed_density > 0 (kg/m^3), or mean, fixed");
  in("chain_width", o.chain_width, render_ranges::chain_width);
  if (std::isinf(o.range_min)) bad("range_min", format_number(o.range_min), "a finite number, or NaN (from the frame)");
  if (std::isinf(o.range_max)) bad("range_max", format_number(o.range_max), "a finite number, or NaN (from the frame)");
  if (std::isfinite(o.range_min) && std::isfinite(o.range_max) && !(o.range_min < o.range_max)) {
    bad("range_min", format_number(o.range_min), "less than range_max = " + format_number(o.range_max));
  }
  if (o.colormap.empty()) bad("colormap", "''", "a colour map name in assets/colormaps (e.g. viridis)");
}

double mean_normal_force(const std::vector<FrameContact>& contacts) {
  double sum = 0;
  std::size_t cnt = 0;
  for (const FrameContact& c : contacts) {
    if (!c.wall) sum += std::abs(c.fn), ++cnt;
  }
  if (cnt == 0) {  // only wall contacts: their mean
    for (const FrameContact& c : contacts) sum += std::abs(c.fn), ++cnt;
  }
  return cnt == 0 ? 0.0 : sum / static_cast<double>(cnt);
}

double chain_reference_force(const std::vector<FrameContact>& contacts, double chain_force) {
  return chain_force > 0 ? chain_force : mean_normal_force(contacts);
}

std::vector<ChainPick> select_chains(const std::vector<FrameContact>& contacts, const RenderOptions& opt,
                                     const std::vector<double>* lith_force) {
  std::vector<ChainPick> picks;
  if (!opt.force_chains || contacts.empty()) return picks;
  const bool lith = opt.chain_scale == "lithostatic";
  double ref = 1;
  if (lith) {
    if (lith_force == nullptr || lith_force->size() != contacts.size())
      throw ParameterError("select_chains: chain_scale = lithostatic needs F_lith(z) for every contact");
  } else {
    ref = chain_reference_force(contacts, opt.chain_force);
  }
  if (!(ref > 0)) return picks;
  picks.reserve(contacts.size());
  for (std::size_t k = 0; k < contacts.size(); ++k) {
    const double f_ref = lith ? (*lith_force)[k] : ref;
    if (!(f_ref > 0)) continue;
    const double ratio = std::abs(contacts[k].fn) / f_ref;
    if (!(ratio >= opt.chain_threshold) || ratio == 0) continue;
    picks.push_back({k, ratio});
  }
  return picks;
}

ChainLegend chain_legend(double chain_force, double mean_fn, bool lithostatic) {
  if (lithostatic) {
    const std::string mean = force_text(mean_fn);
    ChainLegend lg{"|Fn|/F_lith(z)", {}, "<Fn> = " + mean, "x F_lith(z)"};
    for (std::size_t k = 0; k < kChainLegendRatios.size(); ++k) lg.labels[k] = fmt3(kChainLegendRatios[k]);
    return lg;
  }
  const bool fixed = chain_force > 0;
  // constructed, not assigned (GCC 12 -O3 gives a false -Wrestrict on `s = cond ? "a" : "b"`)
  const std::string mean = force_text(mean_fn);
  const Prefix unit = force_prefix(kChainLegendRatios.back() * chain_force);  // the labels' unit: the largest's
  const std::string n = std::string(unit.name) + "N";
  ChainLegend lg{fixed ? "|Fn| (" + n + ")" : std::string("|Fn|/<Fn>"),
                 {},
                 "<Fn> = " + mean,
                 fixed ? n + " (<Fn> = " + mean + ")" : "x <Fn> (" + mean + ")"};
  for (std::size_t k = 0; k < kChainLegendRatios.size(); ++k)
    lg.labels[k] = fmt3(fixed ? kChainLegendRatios[k] * chain_force / unit.scale : kChainLegendRatios[k]);
  return lg;
}

}  // namespace qs
