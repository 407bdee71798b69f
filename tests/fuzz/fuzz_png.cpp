// libFuzzer target: the PNG reader (render/png.h) on arbitrary bytes.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "render/png.h"
#include "sim/core.h"

namespace {
// the per-input files live in memory (/dev/shm, a tmpfs) when there is one: no disk I/O per input
// (removed when the fuzzer exits)
struct Scratch {
  std::string path;
  ~Scratch() {
    std::error_code ec;
    std::filesystem::remove(path, ec);
  }
};
std::string scratch(const std::string& name, const std::string& ext) {
  const std::string dir = std::filesystem::is_directory("/dev/shm") ? "/dev/shm/" : "/tmp/";
  static std::vector<Scratch> made;  // reserved: no reallocation
  if (made.capacity() == 0) made.reserve(4);
  made.push_back({dir + name + std::to_string(getpid()) + ext});
  return made.back().path;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = scratch("qs-fuzz-png-", ".png");
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  try {
    const qs::Image img = qs::read_png(path);
    (void)qs::read_png_text(path);
    if (img.pixels.size() != static_cast<std::size_t>(img.width) * img.height * img.channels) __builtin_trap();
  } catch (const qs::ParameterError&) {
  }
  return 0;
}
