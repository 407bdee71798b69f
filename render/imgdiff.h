#pragma once
// Image comparison for golden-image tests (no OpenGL needed).
//
// Design note: the rule is the idiff / Skia-fuzzy one (../shared/ECOSYSTEM.md 2.8): a pixel
// differs when any channel differs by more than `threshold`; the images match when the fraction
// of differing pixels is at most `tolerance`. The result also gives the largest channel
// difference and the PSNR, and diff_image makes a picture of where the differences are.
// An RGB image compared with an RGBA one is compared as RGBA with the missing alpha = 255, so an
// opaque RGBA image equals its RGB version.

#include <cstddef>
#include <limits>
#include <ostream>
#include <string>

#include "render/png.h"

namespace qs {

struct DiffOptions {
  int threshold = 2;       // a pixel differs when any channel differs by more than this (0..255)
  double tolerance = 0.0;  // allowed fraction of differing pixels, in [0, 1]
  bool overwrite = false;  // imgdiff --out: replace an existing file (never an input)
};

struct DiffResult {
  int max_channel_diff = 0;                               // largest |a - b| over every pixel and compared channel
  std::size_t differing_pixels = 0;                       // pixels with a channel difference > threshold
  std::size_t total_pixels = 0;                           // width * height
  double fraction = 0;                                    // differing_pixels / total_pixels (0 for an empty image)
  double psnr = std::numeric_limits<double>::infinity();  // dB, 10 log10(255^2 / MSE) over every
                                                          // compared channel; +inf when identical
  bool within = true;                                     // fraction <= tolerance
};

/// Throws ParameterError "--threshold = V is out of range; allowed: 0 .. 255" or "--tolerance = V is
/// out of range; allowed: 0 .. 1" (NaN refused).
void check_diff_options(const DiffOptions& opt);

/// Compares a and b (3 or 4 channels each). Throws ParameterError for bad options, an inconsistent
/// image, or "images differ in size: 640x480 vs 641x480".
DiffResult compare_images(const Image& a, const Image& b, const DiffOptions& opt);

/// An RGB picture of the differences, the size of the inputs: `a` as dimmed grey (luminance / 4,
/// so 0..63; alpha ignored) where the pixels are identical, dark yellow (128, 128, 0) where they
/// differ by at most the threshold, and red (R = 160 + 95 min(d, 64) / 64, G = B = 0, d = the
/// pixel's largest channel difference) where they differ by more. Same errors as compare_images.
Image diff_image(const Image& a, const Image& b, const DiffOptions& opt);

/// The `imgdiff` command: reads PNGs `a` and `b`, compares them and prints one line to `report`:
///   max channel difference 37, 12 of 307200 pixels (0.0039 %) beyond 2, PSNR 71.2 dB: within tolerance 0 %
/// (or "NOT within tolerance 0 %"). When `out` is not empty the diff image is written there
/// whatever the result, and a second line says where. Returns 0 within tolerance, 1 not, 2 when a
/// file cannot be read, is not a PNG, or the sizes differ, or the diff image cannot be written
/// (an "imgdiff: error: ..." line naming the file and the problem). Bad options throw
/// ParameterError (check_diff_options) before anything is read, and so does an `out` that is one
/// of the inputs, or exists without opt.overwrite.
int imgdiff_main(const std::string& a, const std::string& b, const std::string& out, const DiffOptions& opt,
                 std::ostream& report);

}  // namespace qs
