// libFuzzer target: the H5MD reader (app/h5md.h), structure-aware. A valid quicksand file is
// written once (5 particles, 3 frames with contacts) and kept as a file image in memory (HDF5's
// core driver: no file per input, nothing left on disk); each input then replaces up to four of its
// datasets by datasets of fuzzed shape and contents (and may rewrite /quicksand/committed), and
// the whole file is read back: meta, counts, every frame, the samples, the result. The reader must
// refuse (ParameterError / IoError) or return consistent data; a crash or a sanitizer report is a
// bug. Raw-byte fuzzing of HDF5's own parser is not the target (that is libhdf5's code).
#include <hdf5.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "app/faults.h"
#include "app/h5md.h"
#include "sim/core.h"

namespace {

// The valid file, as an HDF5 file image in memory: written once to a private folder (the writer
// makes run.h5-style files, with their XDMF sidecars), read into memory, and the folder removed at
// once, so nothing is left on disk (or in /dev/shm) by the fuzzer, also after a crash.
const std::vector<char>& template_image() {
  static const std::vector<char> image = [] {
    qs::quiet_hdf5();
    const std::filesystem::path base = std::filesystem::is_directory("/dev/shm") ? "/dev/shm" : "/tmp";
    const std::filesystem::path dir = base / ("qs-fuzz-h5md-" + std::to_string(getpid()));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    const std::string p = (dir / "template.h5").string();
    qs::RunMeta m;
    m.parameters = {{"name", "fuzz"}};
    m.code_version = "fuzz";
    m.box_width = 0.1;
    m.box_height = 0.1;
    m.material_names = {"bed", "intruder", "wall"};
    m.wall_names = {"floor", "left", "right"};
    m.intruder_id = 4;
    m.n_particles = 5;
    m.write_contacts = true;
    {
      auto w = qs::H5mdWriter::create(p, m);
      for (int k = 0; k < 3; ++k) {
        qs::Frame f;
        f.step = k;
        f.time = 0.001 * k;
        for (std::uint32_t i = 0; i < 5; ++i) {
          f.id.push_back(i);
          f.material.push_back(i == 4 ? 1 : 0);
          f.radius.push_back(0.0025);
          f.x.push_back(0.01 * i);
          f.y.push_back(0.01);
          f.vx.push_back(0);
          f.vy.push_back(-0.1 * k);
          f.w.push_back(0);
        }
        f.contacts = {{0, 1, false, 1.0, 0.1, 1e-6}, {2, 0, true, 2.0, 0.0, 2e-6}};
        f.wall_fx = {0, 1, -1};
        f.wall_fy = {3, 0, 0};
        w.write_frame(f);
        qs::KinematicsSample s;
        s.step = k;
        s.time = f.time;
        w.write_sample(s);
      }
      w.close();
    }
    std::ifstream in(p, std::ios::binary);
    std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::filesystem::remove_all(dir);
    if (bytes.empty()) __builtin_trap();
    return bytes;
  }();
  return image;
}

// opens a file image with HDF5's core driver, in memory (no backing store: nothing is written)
hid_t open_image(const void* data, std::size_t size, unsigned flags) {
  const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  H5Pset_fapl_core(fapl, 1 << 16, 0);
  H5Pset_file_image(fapl, const_cast<void*>(data), size);  // copied into the property list
  const hid_t f = H5Fopen("qs-fuzz-h5md-image", flags, fapl);
  H5Pclose(fapl);
  return f;
}

const char* const kTargets[] = {"/particles/all/position/value",
                                "/particles/all/velocity/value",
                                "/particles/all/angular_velocity/value",
                                "/particles/all/id",
                                "/particles/all/species",
                                "/particles/all/radius",
                                "/particles/all/position/step",
                                "/contacts/pair",
                                "/contacts/wall",
                                "/contacts/offset/value",
                                "/contacts/count/value",
                                "/contacts/fn",
                                "/observables/walls/floor/force/value",
                                "/observables/intruder/depth/value",
                                "/particles/all/box/edges",
                                "/quicksand/committed"};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::vector<char>& tpl = template_image();
  std::size_t p = 0;
  auto byte = [&]() -> std::uint8_t { return p < size ? data[p++] : 0; };
  std::vector<char> patched;
  {
    const hid_t f = open_image(tpl.data(), tpl.size(), H5F_ACC_RDWR);
    if (f < 0) __builtin_trap();  // the template opens
    const int patches = byte() % 5;
    for (int k = 0; k < patches; ++k) {
      const char* target = kTargets[byte() % (sizeof kTargets / sizeof kTargets[0])];
      const int rank = 1 + byte() % 3;
      hsize_t dims[3] = {1, 1, 1}, total = 1;
      for (int r = 0; r < rank; ++r) {
        dims[r] = byte() % 9;
        total *= dims[r];
      }
      const bool is_float = byte() % 2;
      H5Ldelete(f, target, H5P_DEFAULT);
      const hid_t sp = H5Screate_simple(rank, dims, nullptr);
      const hid_t ty = is_float ? H5T_IEEE_F64LE : H5T_STD_I64LE;
      const hid_t d = H5Dcreate2(f, target, ty, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      if (d >= 0) {
        std::vector<std::int64_t> v(total);
        for (auto& x : v) {
          std::uint64_t u = 0;
          for (int b = 0; b < 8; ++b) u = (u << 8) | byte();
          x = static_cast<std::int64_t>(u % 16 == 0 ? u : u % 16);  // mostly small values
        }
        H5Dwrite(d, is_float ? H5T_NATIVE_DOUBLE : H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
        H5Dclose(d);
      }
      H5Sclose(sp);
    }
    // the patched file as it would be on disk: flushed, its image taken, the file closed
    H5Fflush(f, H5F_SCOPE_GLOBAL);
    const ssize_t n = H5Fget_file_image(f, nullptr, 0);
    if (n > 0) {
      patched.resize(static_cast<std::size_t>(n));
      if (H5Fget_file_image(f, patched.data(), patched.size()) != n) patched.clear();
    }
    H5Fclose(f);
  }
  if (patched.empty()) return 0;
  const hid_t f = open_image(patched.data(), patched.size(), H5F_ACC_RDONLY);
  if (f < 0) return 0;
  try {
    const qs::H5mdReader r = qs::H5mdReader::from_open_file(f, "fuzz.h5");
    (void)r.meta();
    const auto c = r.counts();
    for (std::int64_t k = 0; k < c.frames && k < 4; ++k) {
      const qs::Frame fr = r.frame(k);
      if (fr.x.size() != r.meta().n_particles) __builtin_trap();  // a frame is whole or refused
    }
    (void)r.samples();
    (void)r.result();
    (void)r.frame_times();
  } catch (const qs::ParameterError&) {
  } catch (const qs::IoError&) {
  }
  return 0;
}
