// libFuzzer target: the PNG reader (render/png.h) on arbitrary bytes.
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "render/png.h"
#include "sim/core.h"

namespace {
// the per-input file is an anonymous file in memory (memfd_create), read by its /proc/self/fd
// path: no disk I/O per input, and nothing is left behind when the fuzzer exits or crashes
int scratch_fd() {
  static const int fd = [] {
    const int f = memfd_create("qs-fuzz-png", 0);
    if (f < 0) __builtin_trap();
    return f;
  }();
  return fd;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const int fd = scratch_fd();
  static const std::string path = "/proc/self/fd/" + std::to_string(fd);
  if (ftruncate(fd, 0) != 0) __builtin_trap();
  for (std::size_t done = 0; done < size;) {
    const ssize_t n = pwrite(fd, data + done, size - done, static_cast<off_t>(done));
    if (n <= 0) __builtin_trap();
    done += static_cast<std::size_t>(n);
  }
  try {
    const qs::Image img = qs::read_png(path);
    (void)qs::read_png_text(path);
    if (img.pixels.size() != static_cast<std::size_t>(img.width) * img.height * img.channels) __builtin_trap();
  } catch (const qs::ParameterError&) {
  }
  return 0;
}
