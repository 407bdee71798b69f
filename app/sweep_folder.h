#pragma once
// The records of a sweep folder, shared by the runner (sweep_run.cpp), the SLURM writer
// (sweep_slurm.cpp) and the summary (sweep_summary.cpp). Internal to `quicksand sweep`.
//
// Design note: what a case is (finished, failed, interrupted, not started) is decided from these
// records and the case folder alone (see app/sweep.h), so every part reads them through the one
// SweepFolder below. Records are small text files written atomically (temporary file, rename), so
// concurrent writers (SLURM array tasks) and a kill at any moment leave the old or the new file.

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "app/sweep.h"

namespace qs {

/// The record of one ended case (DIR/.sweep/<name>.status): "exit = N", "reason = ...", "wall = s";
/// a finished one also has DIR/.sweep/<name>.result, its run file's /result and d_i.
struct CaseStatus {
  bool present = false;  // false also for a damaged record: the case is looked at again
  int exit = -1;
  std::string reason;
  double wall = 0;  // s, over every attempt (interrupted ones included)
};

std::string read_text(const std::filesystem::path& p);
/// The "key = value" lines of a record file (the first " = " splits; other lines are skipped); empty
/// when the file cannot be opened, `opened` (if given) then false.
std::map<std::string, std::string> read_record(const std::filesystem::path& p, bool* opened = nullptr);

/// "%.6g" for summary fields and messages.
std::string fmt6(double v);

struct SweepFolder {
  std::filesystem::path dir;
  SweepSpec spec;
  std::string file;              // the sweep file (or DIR/.sweep/sweep.toml), for messages
  std::vector<SweepCase> cases;  // the grid, then refinement cases

  std::filesystem::path records() const { return dir / ".sweep"; }
  std::filesystem::path status_path(const SweepCase& c) const { return records() / (c.name + ".status"); }
  std::filesystem::path log_path(const SweepCase& c) const { return records() / "logs" / (c.name + ".log"); }
  /// A finished case's result as "key = value" lines, kept when it ended (write_status).
  std::filesystem::path result_path(const SweepCase& c) const { return records() / (c.name + ".result"); }
  CaseStatus status(const SweepCase& c) const;
  void write_status(const SweepCase& c, const CaseStatus& s) const;
  /// Writes the case's .result record from its run file, when there is one newer than the record
  /// (a case continued with `run --resume DIR --again` rewrites its run file; the summary refreshes it).
  void keep_result(const SweepCase& c) const;
  /// A finished case's /result (numbers as round-trip text) plus "d_i", from its run file, or from
  /// its .result record when the run file is gone; "error" if unreadable.
  std::map<std::string, std::string> result_of(const SweepCase& c) const;
};

using Say = std::function<void(const std::string&)>;

/// DIR/sweep.csv from the records: the varied keys, then regime, Z_max, ..., the run file.
void write_summary(const SweepFolder& f);

/// `sweep DIR --collect`: the summary, and every case not finished named; 1 if any.
int collect_sweep(const SweepFolder& f, const Say& say);

/// `sweep --slurm [--submit]`: DIR/sweep.sbatch over the unfinished cases.
int write_sbatch(const SweepFolder& f, const SweepOptions& o, const Say& say);

}  // namespace qs
