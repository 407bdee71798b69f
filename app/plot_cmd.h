#pragma once
// The `plot` command: the kinematics of one or more result files as one PNG with two panels side
// by side, depth (mm, growing downwards) vs t (s) and velocity (m/s) vs t (s), one series per file
// labelled "<scene name>, psi = <intruder.psi>", drawn by render/plot.h.

#include <string>
#include <vector>

namespace qs {

/// Reads each file's samples (H5mdReader), draws the two panels into a width x height image with
/// the GL backend `gl` ("osmesa" | "egl") and writes it to `out` (PNG). Refuses, with a
/// ParameterError naming it, an existing `out`, no files, or a file without samples; the parent
/// folder of `out` is created if needed. Prints what it wrote. Returns 0.
int cmd_plot(const std::vector<std::string>& files, const std::string& out, const std::string& gl, int width,
             int height);

}  // namespace qs
