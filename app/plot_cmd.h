#pragma once
// The `plot` command: the kinematics of one or more result files as one picture with two panels
// side by side, depth (mm or intruder diameters d_i, growing downwards) vs t (s) and velocity (m/s,
// downward positive) vs t (s), one series per file, drawn by render/plot.h as PNG (GL), SVG or PDF
// (chosen by the output file's extension; the vector formats need no GL context).
//
// Labels: --label per file, else "<scene name>, psi = <intruder.psi>, zeta = <d_i / d_p>"; when two
// runs would get the same label, each is labelled by the scene keys whose values differ between
// the runs ("intruder.zeta = 2, run.max_time = 0.3"), or, if none differ, by its folder.

#include <string>
#include <vector>

#include "render/plot.h"

namespace qs {

struct PlotCmdOptions {
  std::vector<std::string> files;   // run.h5 files, one series each
  std::string out;                  // .png, .svg or .pdf
  std::string gl = "osmesa";        // PNG only
  int width = 1600, height = 700;   // pixels
  std::vector<std::string> labels;  // empty, or one per file
  std::string depth_unit = "mm";    // mm | di (intruder diameters)
  bool overwrite = false;           // replace an existing `out`
};

/// Reads each file's samples (H5mdReader), draws the two panels and writes `out`. Refuses, with a
/// ParameterError naming it, an existing `out` (unless overwrite), no files, a label count other
/// than the file count, a depth unit other than mm | di, an unknown extension, a file without
/// samples; the parent folder of `out` is created if needed. Prints what it wrote. Returns 0.
int cmd_plot(const PlotCmdOptions& o);

/// The former signature: PNG or by extension, default labels, depth in mm.
int cmd_plot(const std::vector<std::string>& files, const std::string& out, const std::string& gl, int width,
             int height);

/// The default labels of the runs (see the header note), one per run: each run's resolved scene
/// parameters (RunMeta::parameters) and its file.
std::vector<std::string> default_run_labels(const std::vector<std::vector<std::pair<std::string, std::string>>>& params,
                                            const std::vector<std::string>& files);

/// Draws `panels` (render/plot.h) into a width x height picture at `out` (which the caller has
/// checked): PNG with the GL backend `gl` and a "Software" text chunk, or SVG / PDF by the
/// extension. Refuses bad panels before a GL context is made (ParameterError); GlError when no
/// context can be made for a PNG.
void write_plot_png(const std::vector<Axes>& panels, const std::string& out, const std::string& gl, int width,
                    int height, const std::string& software);

}  // namespace qs
