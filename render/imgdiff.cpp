#include "render/imgdiff.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "sim/core.h"

namespace qs {
namespace {

std::string size_text(const Image& img) { return std::to_string(img.width) + "x" + std::to_string(img.height); }

void check_pair(const Image& a, const Image& b) {
  check_image(a, "first image");
  check_image(b, "second image");
  if (a.width != b.width || a.height != b.height) {
    throw ParameterError("images differ in size: " + size_text(a) + " vs " + size_text(b));
  }
}

// Largest channel difference of pixel i; an absent alpha counts as 255. Adds the squared
// differences to *sum_sq.
int pixel_diff(const Image& a, const Image& b, std::size_t i, int nc, std::uint64_t* sum_sq) {
  const std::uint8_t* pa = a.pixels.data() + i * static_cast<std::size_t>(a.channels);
  const std::uint8_t* pb = b.pixels.data() + i * static_cast<std::size_t>(b.channels);
  int worst = 0;
  for (int k = 0; k < nc; ++k) {
    const int va = k < a.channels ? pa[k] : 255;
    const int vb = k < b.channels ? pb[k] : 255;
    const int d = std::abs(va - vb);
    worst = std::max(worst, d);
    if (sum_sq) *sum_sq += static_cast<std::uint64_t>(d) * static_cast<std::uint64_t>(d);
  }
  return worst;
}

// A percentage for the report: "0", "0.0039", "0.013", "12.5", "100".
std::string percent_text(double fraction) {
  const double p = 100.0 * fraction;
  if (p == 0.0) return "0";
  char buf[32];
  std::snprintf(buf, sizeof buf, p < 1.0 ? "%.2g" : "%.4g", p);
  return buf;
}

}  // namespace

void check_diff_options(const DiffOptions& opt) {
  if (opt.threshold < 0 || opt.threshold > 255) refuse_range("--threshold", opt.threshold, "0 .. 255");
  if (!(opt.tolerance >= 0.0 && opt.tolerance <= 1.0)) refuse_range("--tolerance", opt.tolerance, "0 .. 1");
}

DiffResult compare_images(const Image& a, const Image& b, const DiffOptions& opt) {
  check_diff_options(opt);
  check_pair(a, b);
  const int nc = std::max(a.channels, b.channels);
  const std::size_t n = static_cast<std::size_t>(a.width) * static_cast<std::size_t>(a.height);
  DiffResult r;
  r.total_pixels = n;
  std::uint64_t sum_sq = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const int d = pixel_diff(a, b, i, nc, &sum_sq);
    r.max_channel_diff = std::max(r.max_channel_diff, d);
    if (d > opt.threshold) ++r.differing_pixels;
  }
  r.fraction = n == 0 ? 0.0 : static_cast<double>(r.differing_pixels) / static_cast<double>(n);
  if (sum_sq > 0) {
    const double mse = static_cast<double>(sum_sq) / (static_cast<double>(n) * nc);
    r.psnr = 10.0 * std::log10(255.0 * 255.0 / mse);
  }
  r.within = r.fraction <= opt.tolerance;
  return r;
}

Image diff_image(const Image& a, const Image& b, const DiffOptions& opt) {
  check_diff_options(opt);
  check_pair(a, b);
  const int nc = std::max(a.channels, b.channels);
  const std::size_t n = static_cast<std::size_t>(a.width) * static_cast<std::size_t>(a.height);
  Image out;
  out.width = a.width;
  out.height = a.height;
  out.channels = 3;
  out.pixels.resize(n * 3);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint8_t* po = out.pixels.data() + i * 3;
    const int d = pixel_diff(a, b, i, nc, nullptr);
    if (d > opt.threshold) {
      po[0] = static_cast<std::uint8_t>(160 + 95 * std::min(d, 64) / 64);
      po[1] = po[2] = 0;
    } else if (d > 0) {
      po[0] = po[1] = 128;
      po[2] = 0;
    } else {
      const std::uint8_t* pa = a.pixels.data() + i * static_cast<std::size_t>(a.channels);
      const int lum = (299 * pa[0] + 587 * pa[1] + 114 * pa[2]) / 1000;  // Rec. 601 luma, 0..255
      po[0] = po[1] = po[2] = static_cast<std::uint8_t>(lum / 4);
    }
  }
  return out;
}

int imgdiff_main(const std::string& a, const std::string& b, const std::string& out, const DiffOptions& opt,
                 std::ostream& report) {
  check_diff_options(opt);
  if (!out.empty()) {  // a tool never overwrites its inputs, nor an existing file unasked
    namespace fs = std::filesystem;
    std::error_code ec;
    for (const std::string& in : {a, b})
      if (out == in || fs::equivalent(out, in, ec))
        throw ParameterError("--out " + out + " is one of the input images; refusing to overwrite it");
    if (fs::exists(out, ec) && !opt.overwrite)
      throw ParameterError("--out " + out + " exists; refusing to overwrite it (give --overwrite)");
  }
  Image ia, ib;
  try {
    ia = read_png(a);
    ib = read_png(b);
  } catch (const ParameterError& e) {
    report << "imgdiff: error: " << e.what() << "\n";
    return 2;
  }
  if (ia.width != ib.width || ia.height != ib.height) {
    report << "imgdiff: error: " << a << " vs " << b << ": images differ in size: " << size_text(ia) << " vs "
           << size_text(ib) << "\n";
    return 2;
  }
  const DiffResult r = compare_images(ia, ib, opt);
  char psnr[32];
  if (std::isinf(r.psnr)) {
    std::snprintf(psnr, sizeof psnr, "inf");
  } else {
    std::snprintf(psnr, sizeof psnr, "%.1f", r.psnr);
  }
  report << "max channel difference " << r.max_channel_diff << ", " << r.differing_pixels << " of " << r.total_pixels
         << " pixels (" << percent_text(r.fraction) << " %) beyond " << opt.threshold << ", PSNR " << psnr
         << " dB: " << (r.within ? "within" : "NOT within") << " tolerance " << percent_text(opt.tolerance) << " %\n";
  if (!out.empty()) {
    try {
      write_png(out, diff_image(ia, ib, opt), 1,
                {{"Software", "quicksand imgdiff"}, {"Comment", "differences of " + a + " and " + b}});
    } catch (const ParameterError& e) {
      report << "imgdiff: error: " << e.what() << "\n";
      return 2;
    }
    report << "diff image written to " << out << "\n";
  }
  return r.within ? 0 : 1;
}

}  // namespace qs
