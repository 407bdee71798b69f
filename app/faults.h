#pragma once
// Faults: signals, exit-code classes, locks on claimed folders, and checks made before any work.
//
// Design note: one exception class per exit-code class, mapped to the code in main() only:
// ParameterError (sim/core.h) -> 2 (bad input), NumericalFailure -> 3, IoError -> 4 (a file or
// folder could not be written or read: disk full, permissions), Interrupted -> 130 (SIGINT) or
// 143 (SIGTERM). SIGINT and SIGTERM only set a flag (stop_flag()); every long phase polls it at
// least every ~0.1 s of wall time and ends cleanly: it writes what it has (a checkpoint, a flush)
// and then throws Interrupted, or returns and lets the caller exit with interrupted_exit_code().
// A claimed folder holds a lock file `.quicksand.lock` ("pid host" inside) held with flock(2):
// the kernel drops the lock when its process dies, even by kill -9, so a lock file whose flock
// is free is stale, and is reported and taken over; a held one refuses at once with its owner.

#include <atomic>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>

#include "sim/core.h"

namespace qs {

/// A file or folder could not be read or written (exit 4); the message names the path.
class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// SIGINT or SIGTERM arrived and the phase stopped cleanly (exit 130 or 143).
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Installs the SIGINT and SIGTERM handlers (idempotent); they set stop_flag().
void install_signal_handlers();
/// Set by SIGINT or SIGTERM.
const std::atomic<bool>& stop_flag();
bool stop_requested();
/// 130 after SIGINT, 143 after SIGTERM (128 + the signal); 130 if none arrived.
int interrupted_exit_code();
/// "SIGINT" or "SIGTERM".
std::string signal_name();
/// Throws Interrupted("<phase> interrupted by SIG...") if a signal arrived.
void throw_if_interrupted(const std::string& phase);
/// For tests: clears the flag.
void reset_stop_flag();

/// An exclusive lock on a folder (a lock file in it, held with flock(2) while the object lives).
class FolderLock {
 public:
  FolderLock() = default;
  /// Takes the lock on `lock_path` at once, or throws ParameterError naming its holder (pid,
  /// host). A stale lock (its holder died) is reported through `stale` and taken over.
  static FolderLock try_acquire(const std::string& lock_path, std::string* stale = nullptr);
  /// Waits for the lock (polling, interruptible: throws Interrupted), calling `waiting(holder)`
  /// once when it has to wait.
  static FolderLock acquire_waiting(const std::string& lock_path,
                                    const std::function<void(const std::string&)>& waiting,
                                    std::string* stale = nullptr);
  FolderLock(FolderLock&& o) noexcept;
  FolderLock& operator=(FolderLock&& o) noexcept;
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;
  ~FolderLock();
  void release();
  bool held() const { return fd_ >= 0; }
  const std::string& path() const { return path_; }

 private:
  int fd_ = -1;
  std::string path_;
};

/// An output folder claimed by this process: created atomically (mkdir) if absent, and locked
/// (FOLDER/.quicksand.lock). If it was created here and nothing was kept in it (keep() not
/// called), it is removed again when the object goes away (a refused or interrupted start leaves
/// no empty folder behind).
class ClaimedFolder {
 public:
  ClaimedFolder() = default;
  /// Refuses with `exists_message` (ParameterError) if the folder exists and !may_exist; refuses
  /// at once if another process holds it; reports a stale lock through `say`.
  static ClaimedFolder claim(const std::string& dir, bool may_exist, const std::string& exists_message,
                             const std::function<void(const std::string&)>& say);
  ClaimedFolder(ClaimedFolder&& o) noexcept;
  ClaimedFolder& operator=(ClaimedFolder&& o) noexcept;
  ~ClaimedFolder();
  bool created() const { return created_; }
  void keep() { kept_ = true; }

 private:
  void drop();
  std::string dir_;
  FolderLock lock_;
  bool created_ = false, kept_ = false;
};

/// Writes `text` to `path` (a temporary of this host, process and call, then rename), so a reader sees
/// the old file or the new one whole and concurrent writers cannot mix; IoError naming the path.
void write_text_file(const std::string& path, const std::string& text);

/// "pid 1234 on host h" of a lock file (empty if it holds nothing readable).
std::string lock_holder(const std::string& lock_path);

/// Refuses (IoError naming the folder and why) unless `dir` can be written: if it exists, a file
/// is created in it and removed; else its nearest existing parent is checked likewise.
void check_writable_folder(const std::string& dir, const std::string& what);

/// Reads a scene file up front: refuses (ParameterError) a directory, a device or another
/// non-regular file, an empty (or whitespace-only) file, or a file over `max_bytes`.
std::string read_scene_file(const std::string& path, std::uintmax_t max_bytes = 1u << 20);

/// Silences HDF5: no automatic error-stack printing (failures become one-line exceptions) and no
/// atexit handler (its "infinite loop closing library" report after a failed flush). First call.
void quiet_hdf5();

/// The machine's physical memory, bytes (0 if unknown).
std::uint64_t physical_memory_bytes();

}  // namespace qs
