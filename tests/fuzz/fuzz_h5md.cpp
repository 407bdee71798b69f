// libFuzzer target: the H5MD reader (app/h5md.h), structure-aware. A valid quicksand file is
// written once (5 particles, 3 frames with contacts) and copied into a compact file: the 1.10
// format (a group's links in its header) and chunks as small as the datasets, 33 KB instead of the
// writer's 633 KB (chunks of up to 8,192 rows, symbol tables of about 2 KB per group), which were
// most of the time per input under ASan. It is kept as a file image in memory (HDF5's core
// driver: no file per input, nothing left on disk); each input opens it, replaces up to four of
// its datasets by datasets of fuzzed shape and contents (and may rewrite /quicksand/committed),
// and reads the whole file back through the same handle: meta, counts, every frame, the samples,
// the result. The reader must refuse (ParameterError / IoError) or return consistent data, and
// close every HDF5 object it opened; a crash, a sanitizer report or a handle left open is a bug.
// Raw-byte fuzzing of HDF5's own parser is not the target (that is libhdf5's code).
#include <hdf5.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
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

// --- the compact copy: every group, dataset, attribute and hard link of the writer's file, each
// chunked dataset re-chunked to its current extent (the data, types, maximum shapes and
// attribute order kept; the reader sees the same file, only smaller) ---

// copies one attribute (the callback of H5Aiterate2)
herr_t copy_attribute(hid_t loc, const char* name, const H5A_info_t*, void* dst) {
  const hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
  const hid_t ty = H5Aget_type(a), sp = H5Aget_space(a);
  const hid_t mem = H5Tget_native_type(ty, H5T_DIR_DEFAULT);
  const hssize_t n = H5Sget_simple_extent_npoints(sp);
  std::vector<unsigned char> buf(H5Tget_size(mem) * static_cast<std::size_t>(n > 0 ? n : 1));
  herr_t rc = H5Aread(a, mem, buf.data());
  if (rc >= 0) {
    const hid_t b = H5Acreate2(*static_cast<const hid_t*>(dst), name, ty, sp, H5P_DEFAULT, H5P_DEFAULT);
    rc = b < 0 ? -1 : H5Awrite(b, mem, buf.data());
    if (b >= 0) H5Aclose(b);
    if (H5Tdetect_class(mem, H5T_VLEN) > 0 || H5Tis_variable_str(mem) > 0)
      H5Dvlen_reclaim(mem, sp, H5P_DEFAULT, buf.data());
  }
  H5Tclose(mem);
  H5Tclose(ty);
  H5Sclose(sp);
  H5Aclose(a);
  return rc < 0 ? -1 : 0;
}

void copy_attributes(hid_t src, hid_t dst) {
  // in creation order where the source tracks it (/parameters does), else by name
  if (H5Aiterate2(src, H5_INDEX_CRT_ORDER, H5_ITER_INC, nullptr, copy_attribute, &dst) < 0 &&
      H5Aiterate2(src, H5_INDEX_NAME, H5_ITER_INC, nullptr, copy_attribute, &dst) < 0)
    __builtin_trap();
}

void copy_dataset(hid_t src_file, const char* name, hid_t dst_file) {
  const hid_t d = H5Dopen2(src_file, name, H5P_DEFAULT);
  const hid_t ty = H5Dget_type(d), sp = H5Dget_space(d), dcpl = H5Dget_create_plist(d);
  const hid_t mem = H5Tget_native_type(ty, H5T_DIR_DEFAULT);
  if (H5Pget_layout(dcpl) == H5D_CHUNKED) {
    hsize_t dims[H5S_MAX_RANK];
    const int rank = H5Sget_simple_extent_dims(sp, dims, nullptr);
    for (int r = 0; r < rank; ++r) dims[r] = dims[r] > 0 ? dims[r] : 1;
    H5Pset_chunk(dcpl, rank, dims);
  }
  const hid_t e = H5Dcreate2(dst_file, name, ty, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  if (e < 0) __builtin_trap();
  const hssize_t n = H5Sget_simple_extent_npoints(sp);
  if (n > 0) {
    std::vector<unsigned char> buf(H5Tget_size(mem) * static_cast<std::size_t>(n));
    if (H5Dread(d, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0) __builtin_trap();
    if (H5Dwrite(e, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0) __builtin_trap();
    if (H5Tdetect_class(mem, H5T_VLEN) > 0 || H5Tis_variable_str(mem) > 0)
      H5Dvlen_reclaim(mem, sp, H5P_DEFAULT, buf.data());
  }
  copy_attributes(d, e);
  H5Dclose(e);
  H5Tclose(mem);
  H5Pclose(dcpl);
  H5Tclose(ty);
  H5Sclose(sp);
  H5Dclose(d);
}

struct CopyState {
  hid_t src, dst;
  std::vector<std::pair<haddr_t, std::string>> copied;  // object address in src -> its first path in dst
};

// each link of the source, parents before children (H5Lvisit's order); a second hard link to an
// object already copied becomes a hard link in the copy too (the clocks' step and time)
herr_t copy_link(hid_t, const char* name, const H5L_info_t* info, void* state) {
  auto& s = *static_cast<CopyState*>(state);
  if (info->type != H5L_TYPE_HARD) __builtin_trap();  // the writer makes hard links only
  for (const auto& [addr, first] : s.copied)
    if (addr == info->u.address) {
      if (H5Lcreate_hard(s.dst, first.c_str(), s.dst, name, H5P_DEFAULT, H5P_DEFAULT) < 0) __builtin_trap();
      return 0;
    }
  s.copied.emplace_back(info->u.address, name);
  H5O_info_t oi;
  if (H5Oget_info_by_name2(s.src, name, &oi, H5O_INFO_BASIC, H5P_DEFAULT) < 0) __builtin_trap();
  if (oi.type == H5O_TYPE_GROUP) {
    const hid_t g = H5Gopen2(s.src, name, H5P_DEFAULT), gcpl = H5Gget_create_plist(g);
    const hid_t h = H5Gcreate2(s.dst, name, H5P_DEFAULT, gcpl, H5P_DEFAULT);
    if (h < 0) __builtin_trap();
    copy_attributes(g, h);
    H5Gclose(h);
    H5Pclose(gcpl);
    H5Gclose(g);
  } else if (oi.type == H5O_TYPE_DATASET) {
    copy_dataset(s.src, name, s.dst);
  } else {
    __builtin_trap();
  }
  return 0;
}

// a new in-memory file holding the compact copy of the file image `image`, returned as its image
std::vector<char> compact_copy(const std::vector<char>& image, const std::string& path);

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
    if (bytes.empty()) __builtin_trap();
    std::vector<char> compact = compact_copy(bytes, (dir / "compact.h5").string());
    std::filesystem::remove_all(dir);
    std::fprintf(stderr, "fuzz_h5md: the template is a %zu-byte file image (the writer's file: %zu bytes)\n",
                 compact.size(), bytes.size());
    return compact;
  }();
  return image;
}

// opens a file image with HDF5's core driver, in memory (no backing store: nothing is written)
hid_t open_image(const void* data, std::size_t size, unsigned flags) {
  const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  H5Pset_fapl_core(fapl, 1 << 12, 0);
  H5Pset_file_image(fapl, const_cast<void*>(data), size);  // copied into the property list
  const hid_t f = H5Fopen("qs-fuzz-h5md-image", flags, fapl);
  H5Pclose(fapl);
  return f;
}

std::vector<char> compact_copy(const std::vector<char>& image, const std::string& path) {
  const hid_t src = open_image(image.data(), image.size(), H5F_ACC_RDONLY);
  // the 1.10 file format: a group's links in its object header (the writer's default, the 1.8
  // format's symbol tables, takes about 2 KB per group); written to a file and closed (an image
  // taken from the open file has a stale superblock checksum in this format)
  const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  H5Pset_libver_bounds(fapl, H5F_LIBVER_V110, H5F_LIBVER_V110);
  const hid_t dst = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
  H5Pclose(fapl);
  if (src < 0 || dst < 0) __builtin_trap();
  const hid_t sroot = H5Gopen2(src, "/", H5P_DEFAULT), droot = H5Gopen2(dst, "/", H5P_DEFAULT);
  copy_attributes(sroot, droot);
  H5Gclose(droot);
  H5Gclose(sroot);
  CopyState state{src, dst, {}};
  if (H5Lvisit(src, H5_INDEX_NAME, H5_ITER_INC, copy_link, &state) < 0) __builtin_trap();
  H5Fclose(dst);
  H5Fclose(src);
  std::ifstream in(path, std::ios::binary);
  std::vector<char> out((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (out.empty()) __builtin_trap();
  // the copy reads as the writer's file does
  const hid_t f = open_image(out.data(), out.size(), H5F_ACC_RDONLY);
  const qs::H5mdReader r = qs::H5mdReader::from_open_file(f, "compact.h5");
  if (r.counts().frames != 3 || r.frame(2).x.size() != 5 || r.frame(2).contacts.size() != 2) __builtin_trap();
  return out;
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
  const hid_t f = open_image(tpl.data(), tpl.size(), H5F_ACC_RDWR);
  if (f < 0) __builtin_trap();  // the template opens
  {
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
    // the patched file is read through the same handle (HDF5 keeps the patched metadata in its
    // cache; the reader sees it through the same API as a file reopened from disk). Taking the
    // image of the open file and reopening it does not work in the 1.10 format the compact
    // template is in (HDF5 refuses the image's superblock), and cost two more copies per input.
  }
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
  // the reader closed everything it opened, also on a refusal (a handle left open would keep the
  // file, and its image, alive)
  if (H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL) != 0) __builtin_trap();
  return 0;
}
