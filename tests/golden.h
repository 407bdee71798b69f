#pragma once
// Golden-image comparison shared by the frame and plot goldens (tests/README.md, "Goldens").
//
// Policy: both GL backends (OSMesa and EGL, Mesa llvmpipe) render byte-identical pixels on this
// Debian 12 stack, so a golden must match exactly, but for a margin of at most kGoldenMaxPixels
// pixels differing by at most kGoldenMaxChannel levels. The reason for the margin: llvmpipe
// compiles its shaders for the host CPU's vector width (SSE/AVX2/AVX-512), which may round the
// coverage of an anti-aliased edge pixel differently by one level on another machine. A changed
// label digit, a moved tick or a wrong colour differs in tens of pixels by tens of levels and fails.
//
// QS_UPDATE_GOLDEN=1 rewrites the golden instead of comparing; it is refused when CI is set, so
// a CI run can never pass by regenerating its own reference.
#include <gtest/gtest.h>

#include <cstdlib>
#include <iostream>
#include <string>

#include "render/imgdiff.h"
#include "render/png.h"

namespace qs::test {

inline constexpr std::size_t kGoldenMaxPixels = 8;
inline constexpr int kGoldenMaxChannel = 2;

/// True when the caller should write the golden instead of comparing (QS_UPDATE_GOLDEN=1); adds
/// a failure and returns false when CI is set as well.
inline bool golden_update_requested() {
  const char* update = std::getenv("QS_UPDATE_GOLDEN");
  if (update == nullptr || std::string(update) != "1") return false;
  const char* ci = std::getenv("CI");
  if (ci != nullptr && *ci != '\0') {
    ADD_FAILURE() << "QS_UPDATE_GOLDEN=1 is refused when CI is set (CI=" << ci
                  << "): a golden is regenerated on purpose on a developer machine and committed with a note "
                     "of what changed and why (tests/README.md)";
    return false;
  }
  return true;
}

/// The comparison itself; on failure writes the rendering and a diff image to the test's temp dir.
inline DiffResult golden_check(const Image& got, const std::string& golden, const std::string& tag) {
  const Image want = read_png(golden);
  DiffOptions d;
  d.threshold = 0;  // count every pixel that differs at all
  d.tolerance = 1.0;
  const DiffResult res = compare_images(got, want, d);
  std::cout << "  [measured] " << tag << ": " << res.differing_pixels << " of " << res.total_pixels
            << " pixels differ from the golden, max channel difference " << res.max_channel_diff << "\n";
  if (res.differing_pixels > kGoldenMaxPixels || res.max_channel_diff > kGoldenMaxChannel) {
    const std::string dir = ::testing::TempDir();
    const std::string got_path = dir + tag + ".png", diff_path = dir + tag + "_diff.png";
    write_png(got_path, got);
    write_png(diff_path, diff_image(got, want, d));
    ADD_FAILURE() << "differs from " << golden << ": " << res.differing_pixels << " pixels, max channel difference "
                  << res.max_channel_diff << " (allowed: at most " << kGoldenMaxPixels << " pixels by at most "
                  << kGoldenMaxChannel << "); rendered: " << got_path << ", diff: " << diff_path
                  << " (if the change is intended, regenerate with QS_UPDATE_GOLDEN=1 and commit it with a note "
                     "of what changed and why: tests/README.md)";
  }
  return res;
}

}  // namespace qs::test
