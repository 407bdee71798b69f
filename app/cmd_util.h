#pragma once
// Small helpers the command files (app/*_cmd.cpp) share: the wall clock, number formats for
// messages and for /result, the stage-timing line. No state.

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "sim/core.h"
#include "sim/stage.h"

namespace qs {

inline constexpr const char* kVersion = QS_VERSION;  // project(VERSION) in CMakeLists.txt

using Clock = std::chrono::steady_clock;
inline double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// Shortest round-trip text: a number stored in /result keeps every bit.
inline std::string full(double v) { return exact_number(v); }

/// "%.4g", for messages.
inline std::string g4(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

/// The final state's hash (ExperimentResult::state_hash) as 16 hex digits.
inline std::string hash_hex(std::uint64_t h) {
  char b[24];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
  return b;
}

/// A command's result file: `path` itself, or path/run.h5 when `path` is a folder (ParameterError
/// when that folder holds none).
std::string run_file_of(const std::string& path);

/// --overwrite for commands whose writers refuse an existing file: without `overwrite`, returns
/// write() (which refuses); with it, each existing path is moved aside (PATH.replaced~), write()
/// runs, and the old files are removed when it returns or put back when it throws.
int replacing(bool overwrite, const std::vector<std::string>& paths, const std::function<int()>& write);

/// Refuses an existing file unless overwrite ("output file PATH exists; refusing to overwrite it
/// (pass --overwrite)"); creates the parent folder.
void prepare_output(const std::string& path, bool overwrite);
/// In a build without GL a plot is refused before anything is computed or written.
void check_plot(bool plot);

/// "stage timings (s, share of stepping): ..." of a world after `wall` seconds of stepping.
template <class W>
void print_stages(const W& w, double wall) {
  const auto& st = w.stage_times();
  std::printf("stage timings (s, share of stepping):");
  for (int s = 0; s < kNumStages; ++s)
    std::printf(" %s %.3f (%.0f%%)", stage_name(s), st.seconds[s], 100.0 * st.seconds[s] / std::max(wall, 1e-12));
  std::printf("\n");
}

}  // namespace qs
