// libFuzzer target: the PNG reader (render/png.h) on arbitrary bytes.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "render/png.h"
#include "sim/core.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/qs-fuzz-png-" + std::to_string(getpid()) + ".png";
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
