// libFuzzer target: the state-file readers (cached beds, bed-preparation and run checkpoints).
// The first byte picks the reader; the rest is the file. With an even second byte the crc32s of
// the container are recomputed over the fuzzed payload, so the fuzzer reaches the field parsing
// and the shape checks behind the checksum, not only the checksum itself.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "app/bed_prep.h"
#include "app/binio.h"
#include "app/experiment.h"
#include "app/scene.h"
#include "app/world_state.h"

namespace {

// a container around `payload` of kind `kind` (the checksums right)
std::string wrap(const std::string& kind, const std::string& payload) {
  std::string h(qs::kContainerSignature, 8);
  auto put = [&h](const auto& v) { h.append(reinterpret_cast<const char*>(&v), sizeof v); };
  put(qs::kContainerVersion);
  put(static_cast<std::uint64_t>(kind.size()));
  h += kind;
  put(static_cast<std::uint64_t>(payload.size()));
  put(qs::crc32_of(payload.data(), payload.size()));
  put(qs::crc32_of(h.data(), h.size()));
  return h + payload;
}

qs::Scene small_scene() {
  qs::Scene s = qs::quick_scene();
  s.bed_count = 40;  // deeper than the floor zone (R + 3 grains) plus a grain
  s.bed_width = 0.03;
  s.render_enabled = false;
  return s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const int which = data[0] % 3;
  const bool fix = data[1] % 2 == 0;
  std::string bytes(reinterpret_cast<const char*>(data + 2), size - 2);
  static const char* kinds[] = {"quicksand-bed-v1", "quicksand-settling-v1", "quicksand-checkpoint-v1"};
  if (fix) bytes = wrap(kinds[which], bytes);
  const qs::Scene s = small_scene();
  try {
    qs::BinReader r(bytes, kinds[which], "fuzz.bin");
    if (which == 2) {
      // the checkpoint reader reads a file: write it where from_checkpoint looks
      const std::string path = "/tmp/qs-fuzz-state-" + std::to_string(getpid()) + ".bin";
      std::ofstream(path, std::ios::binary) << bytes;
      try {
        (void)qs::Experiment::from_checkpoint(s, path);
      } catch (const qs::ParameterError&) {
      }
      std::filesystem::remove(path);
    } else {
      (void)r.str();
      (void)r.pod<double>();
      if (which == 0) {
        (void)r.pod<std::uint8_t>();
        for (int k = 0; k < 4; ++k) (void)r.pod<double>();
        (void)r.vec<qs::ParticleSpec<2>>();
      } else {
        (void)r.pod<double>();
        (void)qs::read_world(
            r, [&](std::vector<qs::ParticleSpec<2>> p) { return qs::scene_world_spec(s, std::move(p), 490.0, 50.0); },
            static_cast<std::size_t>(s.bed_count));
      }
    }
  } catch (const qs::ParameterError&) {
  }
  return 0;
}
