#include "app/faults.h"

#include <fcntl.h>
#include <hdf5.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <utility>

namespace qs {

namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};

extern "C" void on_stop_signal(int sig) {
  int expected = 0;
  g_signal.compare_exchange_strong(expected, sig);
  g_stop.store(true);
}

std::string errno_text(int e) { return std::strerror(e); }

std::string host_name() {
  char h[256] = {0};
  if (gethostname(h, sizeof h - 1) != 0) return "?";
  return h;
}

}  // namespace

void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

const std::atomic<bool>& stop_flag() { return g_stop; }
bool stop_requested() { return g_stop.load(std::memory_order_relaxed); }
int interrupted_exit_code() {
  const int s = g_signal.load();
  return 128 + (s == 0 ? SIGINT : s);
}
std::string signal_name() { return g_signal.load() == SIGTERM ? "SIGTERM" : "SIGINT"; }
void throw_if_interrupted(const std::string& phase) {
  if (stop_requested()) throw Interrupted(phase + " interrupted by " + signal_name());
}
void reset_stop_flag() {
  g_stop.store(false);
  g_signal.store(0);
}

// ---- folder locks ------------------------------------------------------------------------------

std::string lock_holder(const std::string& lock_path) {
  std::ifstream in(lock_path);
  long pid = 0;
  std::string host;
  if (!(in >> pid >> host)) return {};
  return "pid " + std::to_string(pid) + " on host " + host;
}

namespace {

// opens (creating) the lock file; returns the fd
int open_lock(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw IoError(path + ": cannot create the lock file: " + errno_text(errno));
  return fd;
}

void write_owner(int fd, const std::string& path) {
  const std::string who = std::to_string(getpid()) + " " + host_name() + "\n";
  if (ftruncate(fd, 0) != 0 || pwrite(fd, who.data(), who.size(), 0) != static_cast<ssize_t>(who.size()))
    throw IoError(path + ": cannot write the lock file: " + errno_text(errno));
}

}  // namespace

FolderLock FolderLock::try_acquire(const std::string& lock_path, std::string* stale) {
  const int fd = open_lock(lock_path);
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int e = errno;
    ::close(fd);
    if (e == EWOULDBLOCK) {
      const std::string who = lock_holder(lock_path);
      throw ParameterError(
          std::filesystem::path(lock_path).parent_path().string() + " is in use by another quicksand (" +
          (who.empty() ? "lock " + lock_path : who + ", lock " + lock_path) + "); refusing to run a second time on it");
    }
    throw IoError(lock_path + ": cannot lock: " + errno_text(e));
  }
  // we hold it: a holder named in the file died without releasing (kill -9, crash, power loss)
  const std::string who = lock_holder(lock_path);
  if (stale) *stale = who;
  write_owner(fd, lock_path);
  FolderLock l;
  l.fd_ = fd;
  l.path_ = lock_path;
  return l;
}

FolderLock FolderLock::acquire_waiting(const std::string& lock_path,
                                       const std::function<void(const std::string&)>& waiting, std::string* stale) {
  bool told = false;
  for (;;) {
    try {
      return try_acquire(lock_path, stale);
    } catch (const ParameterError&) {
      if (!told && waiting) waiting(lock_holder(lock_path));
      told = true;
    }
    throw_if_interrupted("waiting for " + lock_path);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
}

FolderLock::FolderLock(FolderLock&& o) noexcept : fd_(std::exchange(o.fd_, -1)), path_(std::move(o.path_)) {}
FolderLock& FolderLock::operator=(FolderLock&& o) noexcept {
  if (this != &o) {
    release();
    fd_ = std::exchange(o.fd_, -1);
    path_ = std::move(o.path_);
  }
  return *this;
}
FolderLock::~FolderLock() { release(); }
void FolderLock::release() {
  if (fd_ < 0) return;
  // empty the file first: a lock file naming nobody is not reported as stale
  if (ftruncate(fd_, 0) != 0) {
    // nothing to do: the flock below is what matters
  }
  flock(fd_, LOCK_UN);
  ::close(fd_);
  fd_ = -1;
}

ClaimedFolder ClaimedFolder::claim(const std::string& dir, bool may_exist, const std::string& exists_message,
                                   const std::function<void(const std::string&)>& say) {
  namespace fs = std::filesystem;
  ClaimedFolder c;
  c.dir_ = dir;
  const fs::path p(dir);
  std::error_code ec;
  if (p.has_parent_path() && !p.parent_path().empty()) {
    fs::create_directories(p.parent_path(), ec);
    if (ec) throw IoError(dir + ": cannot create the parent folder: " + ec.message());
  }
  if (::mkdir(dir.c_str(), 0755) == 0) {
    c.created_ = true;
  } else if (errno == EEXIST) {
    if (!fs::is_directory(p, ec)) throw IoError(dir + ": exists and is not a folder");
    if (!may_exist) throw ParameterError(exists_message);
  } else {
    throw IoError(dir + ": cannot create the folder: " + errno_text(errno));
  }
  std::string stale;
  try {
    c.lock_ = FolderLock::try_acquire((p / ".quicksand.lock").string(), &stale);
  } catch (...) {
    c.drop();
    throw;
  }
  if (!stale.empty() && say)
    say("found a stale lock of " + stale + " in " + dir + " (that quicksand died without releasing it); taking over");
  return c;
}

ClaimedFolder::ClaimedFolder(ClaimedFolder&& o) noexcept
    : dir_(std::exchange(o.dir_, std::string())),
      lock_(std::move(o.lock_)),
      created_(std::exchange(o.created_, false)),
      kept_(std::exchange(o.kept_, false)) {}

ClaimedFolder& ClaimedFolder::operator=(ClaimedFolder&& o) noexcept {
  if (this != &o) {
    drop();
    dir_ = std::exchange(o.dir_, std::string());
    lock_ = std::move(o.lock_);
    created_ = std::exchange(o.created_, false);
    kept_ = std::exchange(o.kept_, false);
  }
  return *this;
}

ClaimedFolder::~ClaimedFolder() { drop(); }

void ClaimedFolder::drop() {
  if (created_ && !kept_ && !dir_.empty()) {
    std::error_code ec;
    std::filesystem::remove(std::filesystem::path(dir_) / ".quicksand.lock", ec);
    lock_.release();
    std::filesystem::remove(dir_, ec);  // only if empty
  }
  lock_.release();
  created_ = false;
}

void write_text_file(const std::string& path, const std::string& text) {
  // the temporary is this call's own (host, process, call number): concurrent writers (sweep array
  // tasks on several nodes, two trade commands on one study, threads) each rename a whole file, the
  // last one wins
  static std::atomic<unsigned long> calls{0};
  const std::string tmp = path + ".tmp" + host_name() + "-" + std::to_string(getpid()) + "-" + std::to_string(calls++);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw IoError(path + ": cannot write (" + errno_text(errno) + ")");
  std::size_t off = 0;
  int e = 0;  // the errno of the first failure: write, close or rename
  while (off < text.size()) {
    const ssize_t w = ::write(fd, text.data() + off, text.size() - off);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      e = w < 0 ? errno : ENOSPC;  // a write of 0 bytes: no room
      break;
    }
    off += static_cast<std::size_t>(w);
  }
  if (::close(fd) != 0 && e == 0) e = errno;
  if (e == 0 && std::rename(tmp.c_str(), path.c_str()) != 0) e = errno;
  if (e != 0) {
    std::remove(tmp.c_str());
    throw IoError(path + ": write failed (" + errno_text(e) + ")");
  }
}

// ---- checks before any work ----------------------------------------------------------------------

void check_writable_folder(const std::string& dir, const std::string& what) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path p = fs::absolute(dir, ec);
  if (ec) throw IoError(what + " " + dir + ": " + ec.message());
  // the nearest existing ancestor must be a folder we can write into
  fs::path probe = p;
  while (!fs::exists(probe, ec)) {
    if (!probe.has_parent_path() || probe.parent_path() == probe) break;
    probe = probe.parent_path();
  }
  if (!fs::is_directory(probe, ec))
    throw IoError(what + " " + dir + ": " + probe.string() + " is not a folder (cannot create " + p.string() + ")");
  if (p.filename().string().size() > 255 || p.string().size() > 4000)
    throw IoError(what + " " + dir + ": the name is too long");
  if (access(probe.c_str(), W_OK | X_OK) != 0)
    throw IoError(what + " " + dir + ": " + probe.string() + " is not writable (" + errno_text(errno) + ")");
  // access() ignores a read-only mount: try to create a file
  const fs::path t = probe / (".quicksand-probe-" + std::to_string(getpid()));
  const int fd = ::open(t.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) throw IoError(what + " " + dir + ": cannot write in " + probe.string() + " (" + errno_text(errno) + ")");
  ::close(fd);
  fs::remove(t, ec);
}

std::string read_scene_file(const std::string& path, std::uintmax_t max_bytes) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    throw ParameterError(path + ": cannot open the scene file (" + errno_text(errno) + ")");
  if (S_ISDIR(st.st_mode)) throw ParameterError(path + ": is a folder, not a scene file (TOML)");
  if (!S_ISREG(st.st_mode))
    throw ParameterError(path + ": is not a regular file (a device, pipe or socket); give a scene file (TOML)");
  if (static_cast<std::uintmax_t>(st.st_size) > max_bytes)
    throw ParameterError(path + ": " + std::to_string(st.st_size) + " bytes; a scene file is at most " +
                         std::to_string(max_bytes) + " bytes");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ParameterError(path + ": cannot open the scene file");
  std::string text(static_cast<std::size_t>(st.st_size), '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  bool blank = true;
  for (const char c : text) {
    if (!std::isspace(static_cast<unsigned char>(c))) {
      blank = false;
      break;
    }
  }
  if (blank) throw ParameterError(path + ": the scene file is empty (give at least one key, e.g. name = \"x\")");
  return text;
}

void quiet_hdf5() {
  H5dont_atexit();  // every file is closed by its owner; HDF5's atexit loop only reports failed closes
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

std::uint64_t physical_memory_bytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && size > 0 ? static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(size) : 0;
}

}  // namespace qs
