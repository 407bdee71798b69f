// The HDF5 (H5MD) output layer, its reader, the XDMF sidecar and the LAMMPS-dump export.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "app/export.h"
#include "app/h5md.h"
#include "sim/core.h"

namespace fs = std::filesystem;

namespace qs {
namespace {

// ---------------------------------------------------------------------------------------------
// A synthetic system: N particles with ids 3 i, two materials, three walls; every value depends on
// the frame index k so that frames are distinguishable.

RunMeta make_meta(std::size_t n, bool contacts = true, bool velocities = true) {
  RunMeta m;
  m.parameters = {{"bed.count", std::to_string(n - 1)},
                  {"bed.material.E", "3.37e+09"},  // stored as float64; read back in shortest form
                  {"contact.law", "hertz"},
                  {"time.dt_fraction", "0.2"}};
  m.scene_text = "# test scene\n[bed]\ncount = 4\n";
  m.code_version = "0.1.0-test";
  m.seed = 12345678901234567ull;
  m.box_width = 0.1;
  m.box_height = 0.25;
  m.material_names = {"bed", "intruder"};
  m.wall_names = {"left", "right", "bottom"};
  m.intruder_id = static_cast<std::uint32_t>(3 * (n - 1));
  m.n_particles = n;
  m.write_contacts = contacts;
  m.write_velocities = velocities;
  m.z_surface = 0.123;
  m.dt = 3.1879e-7;
  return m;
}

Frame make_frame(std::int64_t k, std::size_t n, bool velocities = true) {
  Frame f;
  f.step = 1000 * k + 7;
  f.time = 1e-4 * static_cast<double>(k) + 1.0 / 3.0;
  const double kk = static_cast<double>(k);
  for (std::size_t i = 0; i < n; ++i) {
    const double ii = static_cast<double>(i);
    f.id.push_back(static_cast<std::uint32_t>(3 * i));
    f.material.push_back(i + 1 == n ? 1 : 0);
    f.radius.push_back(i + 1 == n ? 5e-3 : 2.5e-3 * (1.0 + 0.01 * ii));
    f.x.push_back(0.01 * ii + 1e-5 * kk + 1.0 / 7.0);
    f.y.push_back(0.02 * ii - 1e-5 * kk + 1.0 / 11.0);
    if (velocities) {
      f.vx.push_back(0.1 * ii - 0.3 * kk);
      f.vy.push_back(-0.2 * ii + 0.01 * kk + 1.0 / 13.0);
      f.w.push_back(1.5 * ii - kk / 17.0);
    }
  }
  const std::size_t nc = static_cast<std::size_t>(k % 3) + 2;
  for (std::size_t c = 0; c < nc; ++c) {
    const bool wall = c + 1 == nc;
    const std::uint32_t i = f.id[c % n];
    const std::uint32_t j = wall ? static_cast<std::uint32_t>(k % 3) : f.id[(c + 1) % n];
    f.contacts.push_back({i, j, wall, 0.5 + kk + 0.1 * static_cast<double>(c), -0.25 * kk / 3.0, 1e-6 * (1.0 + kk)});
  }
  for (int w = 0; w < 3; ++w) {
    f.wall_fx.push_back(0.5 * w - kk / 9.0);
    f.wall_fy.push_back(2.0 * w + kk / 7.0);
  }
  return f;
}

KinematicsSample make_sample(std::int64_t s) {
  const double ss = static_cast<double>(s);
  return {10 * s, 1e-5 * ss, 1e-4 * ss / 3.0, 0.5 - ss / 97.0, -9.81 + ss / 31.0, 0.02 * ss, static_cast<int>(s % 7)};
}

void expect_frame_eq(const Frame& a, const Frame& b) {
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.time, b.time);
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.material, b.material);
  EXPECT_EQ(a.radius, b.radius);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.vx, b.vx);
  EXPECT_EQ(a.vy, b.vy);
  EXPECT_EQ(a.w, b.w);
  EXPECT_EQ(a.wall_fx, b.wall_fx);
  EXPECT_EQ(a.wall_fy, b.wall_fy);
  ASSERT_EQ(a.contacts.size(), b.contacts.size());
  for (std::size_t c = 0; c < a.contacts.size(); ++c) {
    EXPECT_EQ(a.contacts[c].i, b.contacts[c].i);
    EXPECT_EQ(a.contacts[c].j, b.contacts[c].j);
    EXPECT_EQ(a.contacts[c].wall, b.contacts[c].wall);
    EXPECT_EQ(a.contacts[c].fn, b.contacts[c].fn);
    EXPECT_EQ(a.contacts[c].ft, b.contacts[c].ft);
    EXPECT_EQ(a.contacts[c].delta, b.contacts[c].delta);
  }
}

void expect_sample_eq(const KinematicsSample& a, const KinematicsSample& b) {
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.time, b.time);
  EXPECT_EQ(a.depth, b.depth);
  EXPECT_EQ(a.velocity, b.velocity);
  EXPECT_EQ(a.acceleration, b.acceleration);
  EXPECT_EQ(a.force, b.force);
  EXPECT_EQ(a.contacts, b.contacts);
}

std::int64_t contacts_of(std::int64_t frames) {
  std::int64_t c = 0;
  for (std::int64_t k = 0; k < frames; ++k) c += k % 3 + 2;
  return c;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + what.size())) ++n;
  return n;
}

std::string num(double v) {
  std::array<char, 64> b{};
  auto r = std::to_chars(b.data(), b.data() + b.size(), v);
  return std::string(b.data(), r.ptr);
}

/// A python interpreter that has h5py, or "" (checked once).
const std::string& python_with_h5py() {
  static const std::string py = [] {
    for (const char* cand : {"python3", "/usr/bin/python3"}) {
      const std::string cmd = std::string(cand) + " -c \"import h5py, numpy\" >/dev/null 2>&1";
      if (std::system(cmd.c_str()) == 0) return std::string(cand);
    }
    return std::string();
  }();
  return py;
}

const fs::path& check_script() {
  static const fs::path p =
      fs::path(QS_SOURCE_DIR) / "tests" / "check_h5md.py";  // __FILE__ is relative to the build dir
  return p;
}

int run(const std::string& cmd) {
  const int r = std::system(cmd.c_str());
  return WIFEXITED(r) ? WEXITSTATUS(r) : -1;
}

/// A fresh folder per test, removed afterwards.
class H5mdTest : public ::testing::Test {
 protected:
  void SetUp() override {
    static int counter = 0;
    dir_ = fs::temp_directory_path() / ("qs_h5md_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) +
                                        "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    if (!HasFailure()) fs::remove_all(dir_, ec);
  }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }

  /// Writes `frames` frames (N = n) and `samples` samples to `path` and closes it.
  static void write_run(const std::string& path, std::size_t n, std::int64_t frames, std::int64_t samples) {
    auto w = H5mdWriter::create(path, make_meta(n));
    for (std::int64_t k = 0; k < frames; ++k) w.write_frame(make_frame(k, n));
    for (std::int64_t s = 0; s < samples; ++s) w.write_sample(make_sample(s));
    w.close();
  }

  fs::path dir_;
};

// Raw HDF5 access for checking the layout independently of H5mdReader.
struct RawFile {
  explicit RawFile(const std::string& path) : id(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT)) {}
  ~RawFile() {
    if (id >= 0) H5Fclose(id);
  }
  bool exists(const std::string& p) const { return H5Lexists(id, p.c_str(), H5P_DEFAULT) > 0; }
  std::vector<hsize_t> dims(const std::string& p) const {
    const hid_t d = H5Dopen2(id, p.c_str(), H5P_DEFAULT);
    const hid_t s = H5Dget_space(d);
    std::vector<hsize_t> v(static_cast<std::size_t>(H5Sget_simple_extent_ndims(s)));
    H5Sget_simple_extent_dims(s, v.data(), nullptr);
    H5Sclose(s);
    H5Dclose(d);
    return v;
  }
  std::vector<int> int_attr(const std::string& obj, const std::string& name) const {
    const hid_t a = H5Aopen_by_name(id, obj.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
    const hid_t s = H5Aget_space(a);
    std::vector<int> v(static_cast<std::size_t>(H5Sget_simple_extent_npoints(s)));
    H5Aread(a, H5T_NATIVE_INT, v.data());
    H5Sclose(s);
    H5Aclose(a);
    return v;
  }
  std::string str_attr(const std::string& obj, const std::string& name) const {
    const hid_t a = H5Aopen_by_name(id, obj.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
    const hid_t t = H5Aget_type(a);
    // H5MD strings: variable-length UTF-8
    EXPECT_EQ(H5Tis_variable_str(t), 1) << obj << " " << name;
    EXPECT_EQ(H5Tget_cset(t), H5T_CSET_UTF8) << obj << " " << name;
    char* p = nullptr;
    H5Aread(a, t, &p);
    std::string v = p ? p : "";
    H5free_memory(p);
    H5Tclose(t);
    H5Aclose(a);
    return v;
  }
  double double_attr(const std::string& obj, const std::string& name) const {
    const hid_t a = H5Aopen_by_name(id, obj.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
    const hid_t t = H5Aget_type(a);
    EXPECT_EQ(H5Tget_class(t), H5T_FLOAT) << obj << " " << name;
    double v = 0;
    H5Aread(a, H5T_NATIVE_DOUBLE, &v);
    H5Tclose(t);
    H5Aclose(a);
    return v;
  }
  std::vector<double> doubles(const std::string& p) const {
    const hid_t d = H5Dopen2(id, p.c_str(), H5P_DEFAULT);
    const hid_t s = H5Dget_space(d);
    std::vector<double> v(static_cast<std::size_t>(H5Sget_simple_extent_npoints(s)));
    H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Sclose(s);
    H5Dclose(d);
    return v;
  }
  hid_t id;
};

// ---------------------------------------------------------------------------------------------

using H5mdRoundTrip = H5mdTest;

TEST_F(H5mdRoundTrip, ThreeFramesFiftySamplesReadBackExactly) {
  const std::string path = file("run.h5");
  const std::size_t n = 5;
  write_run(path, n, 3, 50);

  const H5mdReader r(path);
  EXPECT_EQ(r.meta(), make_meta(n));
  EXPECT_EQ(r.counts(), (H5mdCounts{3, 50, contacts_of(3)}));
  for (std::int64_t k = 0; k < 3; ++k) {
    SCOPED_TRACE("frame " + std::to_string(k));
    expect_frame_eq(r.frame(k), make_frame(k, n));
  }
  const auto s = r.samples();
  ASSERT_EQ(s.size(), 50u);
  for (std::int64_t i = 0; i < 50; ++i) expect_sample_eq(s[static_cast<std::size_t>(i)], make_sample(i));
  EXPECT_EQ(r.frame_steps(), (std::vector<std::int64_t>{7, 1007, 2007}));
  EXPECT_TRUE(r.result().empty());
  EXPECT_THROW(r.frame(3), ParameterError);

  // The H5MD mandatory items and the shapes, read with the plain HDF5 API.
  const RawFile f(path);
  ASSERT_GE(f.id, 0);
  EXPECT_EQ(f.int_attr("/h5md", "version"), (std::vector<int>{1, 1}));
  EXPECT_EQ(f.str_attr("/h5md/creator", "name"), "quicksand");
  EXPECT_EQ(f.str_attr("/h5md/creator", "version"), "0.1.0-test");
  EXPECT_EQ(f.str_attr("/h5md/author", "name"), "quicksand user");
  EXPECT_EQ(f.int_attr("/particles/all/box", "dimension"), (std::vector<int>{2}));
  for (const char* p : {"/particles/all/position/step", "/particles/all/position/time", "/particles/all/position/value",
                        "/particles/all/velocity/step", "/observables/intruder/contacts/time", "/contacts/offset/step",
                        "/observables/walls/bottom/force/time"})
    EXPECT_TRUE(f.exists(p)) << p;
  EXPECT_EQ(f.dims("/particles/all/position/value"), (std::vector<hsize_t>{3, n, 2}));
  EXPECT_EQ(f.dims("/particles/all/position/step"), (std::vector<hsize_t>{3}));
  EXPECT_EQ(f.dims("/particles/all/velocity/value"), (std::vector<hsize_t>{3, n, 2}));
  EXPECT_EQ(f.dims("/particles/all/angular_velocity/value"), (std::vector<hsize_t>{3, n}));
  EXPECT_EQ(f.dims("/particles/all/id"), (std::vector<hsize_t>{n}));
  EXPECT_EQ(f.dims("/particles/all/species"), (std::vector<hsize_t>{n}));
  EXPECT_EQ(f.dims("/particles/all/radius"), (std::vector<hsize_t>{n}));
  EXPECT_EQ(f.dims("/observables/intruder/depth/value"), (std::vector<hsize_t>{50}));
  EXPECT_EQ(f.dims("/observables/walls/left/force/value"), (std::vector<hsize_t>{3, 2}));
  EXPECT_EQ(f.dims("/observables/coordination_number/value"), (std::vector<hsize_t>{3}));
  EXPECT_EQ(f.dims("/contacts/pair"), (std::vector<hsize_t>{static_cast<hsize_t>(contacts_of(3)), 2}));
  EXPECT_EQ(f.dims("/contacts/fn"), (std::vector<hsize_t>{static_cast<hsize_t>(contacts_of(3))}));
  EXPECT_EQ(f.str_attr("/particles/all/position/value", "unit"), "m");
  EXPECT_EQ(f.str_attr("/observables/intruder/force/value", "unit"), "N");
  EXPECT_EQ(f.double_attr("/parameters", "bed.material.E"), 3.37e9);
  EXPECT_EQ(f.str_attr("/parameters", "contact.law"), "hertz");
  // The box is an element: {W, top} per frame, top = the highest particle top so far (or the initial height)
  std::vector<double> edges;
  double top = 0.25;
  for (std::int64_t k = 0; k < 3; ++k) {
    const Frame fr = make_frame(k, n);
    for (std::size_t i = 0; i < n; ++i) top = std::max(top, fr.y[i] + fr.radius[i]);
    edges.insert(edges.end(), {0.1, top});
  }
  EXPECT_EQ(f.doubles("/particles/all/box/edges/value"), edges);
  EXPECT_TRUE(f.exists("/particles/all/box/edges/step"));
  EXPECT_EQ(r.box_tops(), (std::vector<double>{edges[1], edges[3], edges[5]}));
  // Coordination = 2 * particle-particle contacts / N: frame k has k % 3 + 1 of them.
  EXPECT_EQ(f.doubles("/observables/coordination_number/value"), (std::vector<double>{2.0 / 5, 4.0 / 5, 6.0 / 5}));
}

TEST_F(H5mdRoundTrip, WithoutVelocitiesAndContacts) {
  const std::string path = file("lean.h5");
  const std::size_t n = 4;
  {
    auto w = H5mdWriter::create(path, make_meta(n, false, false));
    for (std::int64_t k = 0; k < 2; ++k) w.write_frame(make_frame(k, n, false));
  }  // the destructor closes
  const H5mdReader r(path);
  EXPECT_EQ(r.meta(), make_meta(n, false, false));
  EXPECT_EQ(r.counts(), (H5mdCounts{2, 0, 0}));
  Frame expect = make_frame(1, n, false);
  expect.contacts.clear();
  expect_frame_eq(r.frame(1), expect);
  const RawFile f(path);
  EXPECT_FALSE(f.exists("/contacts"));
  EXPECT_FALSE(f.exists("/particles/all/velocity"));
  // Coordination is computed from the frame's contacts even when they are not stored.
  EXPECT_EQ(f.doubles("/observables/coordination_number/value"), (std::vector<double>{2.0 / 4, 4.0 / 4}));
}

TEST_F(H5mdRoundTrip, SameRunGivesByteIdenticalFiles) {
  // No object modification times are stored, so the output is deterministic.
  fs::create_directories(dir_ / "a");
  fs::create_directories(dir_ / "b");
  write_run(file("a/run.h5"), 5, 3, 50);
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));  // HDF5 object times have 1 s resolution
  write_run(file("b/run.h5"), 5, 3, 50);
  const std::string a = read_text(dir_ / "a" / "run.h5"), b = read_text(dir_ / "b" / "run.h5");
  EXPECT_GT(a.size(), 1000u);
  EXPECT_TRUE(a == b) << "the two files differ";
  EXPECT_EQ(read_text(dir_ / "a" / "run.xdmf"), read_text(dir_ / "b" / "run.xdmf"));
}

/// FNV-1a 64 of a file's bytes, from FNV's published offset basis (the pinned values below were
/// made with it; the project's own hashes start from kFnv1aStart, sim/core.h).
std::uint64_t file_hash(const fs::path& p) { return fnv1a(read_text(p), 14695981039346656037ull); }

TEST_F(H5mdRoundTrip, FileBytesArePinned) {
  // The writer's output for a fixed input, byte for byte, as it was before app/h5md.cpp was split
  // (io helper, issue 15): create, 4 frames, 70 samples, flush, reopen keeping 3 frames and 50
  // samples, 2 more frames, close, write_result; and the .xdmf text. A refactoring of the writer
  // must leave both hashes unchanged. The numbers pin HDF5 1.10.8's encoding (Debian 12): on
  // another HDF5 version recompute them with the writer of a known-good commit.
  const std::string path = file("run.h5");
  const std::size_t n = 5;
  {
    auto w = H5mdWriter::create(path, make_meta(n));
    for (std::int64_t k = 0; k < 4; ++k) w.write_frame(make_frame(k, n));
    for (std::int64_t s = 0; s < 70; ++s) w.write_sample(make_sample(s));
    w.flush();
  }
  {
    auto w = H5mdWriter::reopen(path, {3, 50, contacts_of(3)});
    for (std::int64_t k = 3; k < 5; ++k) w.write_frame(make_frame(k, n));
    for (std::int64_t s = 50; s < 60; ++s) w.write_sample(make_sample(s));
    w.close();
  }
  H5mdWriter::write_result(path, {{"regime", "terminal"}, {"z_max", "0.0421"}, {"steps", "12"}, {"arrested", "true"}},
                           {"regime"});
  EXPECT_EQ(file_hash(path), 0xee9e174e1dbd3c29ull) << std::hex << "run.h5 hash 0x" << file_hash(path);
  EXPECT_EQ(file_hash(dir_ / "run.xdmf"), 0x2c7e87a6f8f94ae8ull)
      << std::hex << "run.xdmf hash 0x" << file_hash(dir_ / "run.xdmf");
}

TEST_F(H5mdRoundTrip, ResultAttributes) {
  const std::string path = file("run.h5");
  write_run(path, 5, 1, 3);
  H5mdWriter::write_result(path, {{"regime", "terminal"}, {"z_max", "0.0421"}, {"v_terminal", "0.31"}});
  EXPECT_EQ(H5mdReader(path).result(), (std::vector<std::pair<std::string, std::string>>{
                                           {"regime", "terminal"}, {"z_max", "0.0421"}, {"v_terminal", "0.31"}}));
  H5mdWriter::write_result(path, {{"regime", "bounce"}});  // replaced, the others kept
  const auto res = H5mdReader(path).result();
  ASSERT_EQ(res.size(), 3u);
  EXPECT_EQ(res.back(), (std::pair<std::string, std::string>{"regime", "bounce"}));
  EXPECT_EQ(H5mdReader(path).counts(), (H5mdCounts{1, 3, 2}));
}

TEST_F(H5mdRoundTrip, RefusesBadFramesAndMetadata) {
  const std::string path = file("run.h5");
  auto w = H5mdWriter::create(path, make_meta(5));
  Frame f = make_frame(0, 4);
  EXPECT_THROW(w.write_frame(f), ParameterError);  // 4 particles, file has 5
  f = make_frame(0, 5);
  std::swap(f.id[1], f.id[2]);
  EXPECT_THROW(w.write_frame(f), ParameterError);  // not ordered by id
  f = make_frame(0, 5);
  f.wall_fx.pop_back();
  EXPECT_THROW(w.write_frame(f), ParameterError);  // one wall force missing
  w.write_frame(make_frame(0, 5));
  f = make_frame(1, 5);
  f.id[4] += 1;
  EXPECT_THROW(w.write_frame(f), ParameterError);  // ids changed
  EXPECT_EQ(w.counts(), (H5mdCounts{1, 0, 2}));
  w.close();
  EXPECT_EQ(H5mdReader(path).counts(), (H5mdCounts{1, 0, 2}));

  RunMeta bad = make_meta(5);
  bad.wall_names = {"left", "a/b"};
  EXPECT_THROW(H5mdWriter::create(file("bad1.h5"), bad), ParameterError);
  bad = make_meta(5);
  bad.parameters.push_back({"seed", "1"});
  EXPECT_THROW(H5mdWriter::create(file("bad2.h5"), bad), ParameterError);
  EXPECT_FALSE(fs::exists(file("bad1.h5")));
  EXPECT_FALSE(fs::exists(file("bad2.h5")));
}

// ---------------------------------------------------------------------------------------------

using H5mdPython = H5mdTest;

TEST_F(H5mdPython, LayoutAndValuesCheckedWithH5py) {
  if (python_with_h5py().empty()) GTEST_SKIP() << "no python3 with h5py";
  ASSERT_TRUE(fs::exists(check_script())) << check_script() << " not found";
  const std::string path = file("run.h5");
  const std::size_t n = 5;
  write_run(path, n, 3, 50);

  // The expected values, as JSON (shortest round-trip doubles, so python compares exactly).
  std::string j = "{\"n\": 5, \"frames\": 3, \"samples\": 50, \"contacts\": " + std::to_string(contacts_of(3));
  j += ", \"code_version\": \"0.1.0-test\", \"edges\": [0.1, 0.25], \"seed\": 12345678901234567";
  j += ", \"ids\": [0, 3, 6, 9, 12], \"steps\": [7, 1007, 2007], \"walls\": [\"left\", \"right\", \"bottom\"]";
  j += ", \"materials\": [\"bed\", \"intruder\"], \"scene_text\": \"# test scene\\n[bed]\\ncount = 4\\n\"";
  j += ", \"positions\": [";
  for (int k = 0; k < 3; ++k) {
    const Frame f = make_frame(k, n);
    for (int i : {0, 4}) {
      j += (k || i ? ", [" : "[") + std::to_string(k) + ", " + std::to_string(i) + ", " +
           num(f.x[static_cast<std::size_t>(i)]) + ", " + num(f.y[static_cast<std::size_t>(i)]) + "]";
    }
  }
  j += "], \"depth\": [";
  for (int s = 0; s < 50; ++s) j += (s ? ", " : "") + num(make_sample(s).depth);
  j += "], \"coordination\": [0.4, 0.8, 1.2], \"parameters\": {";
  const auto params = make_meta(n).parameters;
  for (std::size_t i = 0; i < params.size(); ++i)
    j += (i ? ", \"" : "\"") + params[i].first + "\": " +
         (params[i].first == "contact.law" ? "\"" + params[i].second + "\"" : params[i].second);  // numbers as numbers
  j += "}}";
  const std::string json = file("expected.json");
  std::ofstream(json) << j;

  const std::string cmd = python_with_h5py() + " " + check_script().string() + " " + path + " " + json;
  EXPECT_EQ(run(cmd), 0) << cmd;
}

// ---------------------------------------------------------------------------------------------

using H5mdKill = H5mdTest;

TEST_F(H5mdKill, SigkilledWriterLeavesFlushedFramesReadableAndResumable) {
  const std::string path = file("killed.h5");
  const std::size_t n = 2000;  // 80 kB per frame: the unflushed writes reach the file in pieces
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::close(fds[0]);
    int code = 0;
    try {
      auto w = H5mdWriter::create(path, make_meta(n));
      const auto t0 = std::chrono::steady_clock::now();
      for (std::int64_t k = 0;; ++k) {
        w.write_frame(make_frame(k, n));
        w.write_sample(make_sample(k));
        if (k < 5) w.flush();
        // A byte after each of the 5 flushes, one more once 20 unflushed frames are written; then
        // the parent kills it while it keeps writing.
        if (k < 5 || k == 25) {
          const char c = k < 5 ? 'f' : 'u';
          if (::write(fds[1], &c, 1) != 1) _exit(5);
        }
        if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(60)) break;  // never killed
      }
      code = 4;
    } catch (...) {
      code = 3;
    }
    _exit(code);
  }
  ::close(fds[1]);
  int flushed = 0;
  char c = 0;
  while (flushed < 5 && ::read(fds[0], &c, 1) == 1) ++flushed;
  ASSERT_EQ(flushed, 5) << "the child stopped before its 5th flush";
  ASSERT_EQ(::read(fds[0], &c, 1), 1);  // 20 frames after the last flush
  EXPECT_EQ(c, 'u');
  ::close(fds[0]);
  {
    // While the child is still writing: a SWMR reader sees the flushed frames.
    const H5mdReader live(path);
    EXPECT_EQ(live.counts().frames, 5);
    expect_frame_eq(live.frame(4), make_frame(4, n));
  }
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "child exited with " << status;

  {
    const H5mdReader r(path);
    const auto c5 = r.counts();
    // Exactly what was flushed: 5 frames, 5 samples, their contacts.
    EXPECT_EQ(c5, (H5mdCounts{5, 5, contacts_of(5)}));
    EXPECT_EQ(r.meta(), make_meta(n));
    for (std::int64_t k = 0; k < c5.frames; ++k) {
      SCOPED_TRACE("frame " + std::to_string(k));
      expect_frame_eq(r.frame(k), make_frame(k, n));
    }
    const auto s = r.samples();
    ASSERT_EQ(s.size(), 5u);
    for (std::size_t i = 0; i < 5; ++i) expect_sample_eq(s[i], make_sample(static_cast<std::int64_t>(i)));
    // The sidecar matches the last flush.
    const std::string x = read_text(dir_ / "killed.xdmf");
    EXPECT_EQ(count_of(x, "<Grid Name=\"frame"), 5u);
  }

  // Resume the killed run from its last flush and finish it cleanly.
  {
    auto w = H5mdWriter::reopen(path, {5, 5, contacts_of(5)});
    EXPECT_EQ(w.counts(), (H5mdCounts{5, 5, contacts_of(5)}));
    for (std::int64_t k = 5; k < 7; ++k) {
      w.write_frame(make_frame(k, n));
      w.write_sample(make_sample(k));
    }
    w.close();
  }
  const H5mdReader r(path);
  EXPECT_EQ(r.counts(), (H5mdCounts{7, 7, contacts_of(7)}));
  for (std::int64_t k = 0; k < 7; ++k) {
    SCOPED_TRACE("resumed frame " + std::to_string(k));
    expect_frame_eq(r.frame(k), make_frame(k, n));
  }
  // Cleanly closed now: opens without SWMR too.
  const RawFile f(path);
  EXPECT_GE(f.id, 0);
  EXPECT_EQ(f.dims("/particles/all/position/value"), (std::vector<hsize_t>{7, n, 2}));
}

// ---------------------------------------------------------------------------------------------

using H5mdReopen = H5mdTest;

TEST_F(H5mdReopen, TruncatesToKeptCountsAndAppends) {
  const std::string path = file("run.h5");
  const std::size_t n = 5;
  write_run(path, n, 6, 12);
  {
    // Inconsistent requests are refused and leave the file alone.
    EXPECT_THROW(H5mdWriter::reopen(path, {7, 12, contacts_of(6)}), ParameterError);     // more than there is
    EXPECT_THROW(H5mdWriter::reopen(path, {4, 8, contacts_of(4) + 1}), ParameterError);  // not frame 4's start
    EXPECT_THROW(H5mdWriter::reopen(file("missing.h5"), {0, 0, 0}), ParameterError);
    EXPECT_EQ(H5mdReader(path).counts(), (H5mdCounts{6, 12, contacts_of(6)}));
  }
  {
    auto w = H5mdWriter::reopen(path, {4, 8, contacts_of(4)});
    EXPECT_EQ(w.counts(), (H5mdCounts{4, 8, contacts_of(4)}));
    w.write_frame(make_frame(100, n));
    w.write_frame(make_frame(101, n));
    for (std::int64_t s = 200; s < 203; ++s) w.write_sample(make_sample(s));
    w.close();
  }
  const H5mdReader r(path);
  const std::int64_t contacts = contacts_of(4) + (100 % 3 + 2) + (101 % 3 + 2);
  EXPECT_EQ(r.counts(), (H5mdCounts{6, 11, contacts}));
  for (std::int64_t k = 0; k < 4; ++k) expect_frame_eq(r.frame(k), make_frame(k, n));
  expect_frame_eq(r.frame(4), make_frame(100, n));
  expect_frame_eq(r.frame(5), make_frame(101, n));
  const auto s = r.samples();
  ASSERT_EQ(s.size(), 11u);
  for (std::int64_t i = 0; i < 8; ++i) expect_sample_eq(s[static_cast<std::size_t>(i)], make_sample(i));
  for (std::int64_t i = 0; i < 3; ++i) expect_sample_eq(s[static_cast<std::size_t>(8 + i)], make_sample(200 + i));
  const RawFile f(path);
  EXPECT_EQ(f.dims("/particles/all/position/value"), (std::vector<hsize_t>{6, n, 2}));
  EXPECT_EQ(f.dims("/contacts/pair"), (std::vector<hsize_t>{static_cast<hsize_t>(contacts), 2}));
  EXPECT_EQ(f.dims("/observables/intruder/force/value"), (std::vector<hsize_t>{11}));
}

// ---------------------------------------------------------------------------------------------

using H5mdCreate = H5mdTest;

TEST_F(H5mdCreate, RefusesToOverwriteAnExistingFile) {
  const std::string path = file("precious.h5");
  const std::string content = "precious results, not HDF5\n";
  std::ofstream(path, std::ios::binary) << content;
  try {
    (void)H5mdWriter::create(path, make_meta(5));
    FAIL() << "create() overwrote " << path;
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("exists"), std::string::npos) << e.what();
  }
  EXPECT_EQ(fs::file_size(path), content.size());
  EXPECT_EQ(read_text(path), content);

  // Also an existing quicksand file.
  const std::string run = file("run.h5");
  write_run(run, 5, 2, 2);
  const auto size = fs::file_size(run);
  const std::string before = read_text(run);
  EXPECT_THROW(H5mdWriter::create(run, make_meta(5)), ParameterError);
  EXPECT_EQ(fs::file_size(run), size);
  EXPECT_EQ(read_text(run), before);
}

// ---------------------------------------------------------------------------------------------

using H5mdXdmf = H5mdTest;

TEST_F(H5mdXdmf, SidecarFollowsEveryFlush) {
  const std::string path = file("run.h5");
  const std::size_t n = 5;
  auto w = H5mdWriter::create(path, make_meta(n));
  EXPECT_EQ(w.xdmf_path(), file("run.xdmf"));
  for (std::int64_t k = 0; k < 3; ++k) w.write_frame(make_frame(k, n));
  EXPECT_FALSE(fs::exists(file("run.xdmf")));
  w.flush();
  ASSERT_TRUE(fs::exists(file("run.xdmf")));
  std::string x = read_text(file("run.xdmf"));
  EXPECT_EQ(x.rfind("<?xml", 0), 0u);
  EXPECT_EQ(count_of(x, "<Grid Name=\"frame"), 3u);
  EXPECT_EQ(count_of(x, "CollectionType=\"Temporal\""), 1u);
  EXPECT_EQ(count_of(x, "TopologyType=\"Polyvertex\" NumberOfElements=\"5\""), 3u);
  EXPECT_EQ(count_of(x, "GeometryType=\"XY\""), 3u);
  // no HyperSlab items (ParaView 5.11's XDMF 3 readers crash on them): per-frame virtual datasets
  EXPECT_EQ(count_of(x, "HyperSlab"), 0u);
  EXPECT_EQ(count_of(x, ">run.xdmf.h5:/connectivity<"), 3u);  // explicit Polyvertex connectivity
  EXPECT_EQ(count_of(x, ">run.xdmf.h5:/position/2<"), 1u);    // relative to the sidecar
  EXPECT_EQ(count_of(x, ">run.xdmf.h5:/velocity/2<"), 1u);
  EXPECT_EQ(count_of(x, "run.h5:/particles/all/radius"), 3u);
  EXPECT_EQ(count_of(x, "run.h5:/particles/all/species"), 3u);
  EXPECT_TRUE(fs::exists(file("run.xdmf.h5")));
  EXPECT_NE(x.find("<Time Value=\"" + num(make_frame(2, n).time) + "\"/>"), std::string::npos);
  EXPECT_EQ(x.find("</Xdmf>"), x.size() - 8);

  w.write_frame(make_frame(3, n));  // not flushed: the sidecar still describes 3 frames
  EXPECT_EQ(count_of(read_text(file("run.xdmf")), "<Grid Name=\"frame"), 3u);
  w.close();
  x = read_text(file("run.xdmf"));
  EXPECT_EQ(count_of(x, "<Grid Name=\"frame"), 4u);
  for (const auto& e : fs::directory_iterator(dir_))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();  // no temp left

  // write_xdmf() from the file gives the same sidecar.
  write_xdmf(path, file("again.xdmf"));
  std::string again = read_text(file("again.xdmf"));
  for (auto at = again.find("again.xdmf.h5"); at != std::string::npos; at = again.find("again.xdmf.h5"))
    again.replace(at, 13, "run.xdmf.h5");
  EXPECT_EQ(again, x);
  // Into another folder: the reference is relative to it.
  fs::create_directories(dir_ / "sub");
  write_xdmf(path, (dir_ / "sub" / "run.xdmf").string());
  EXPECT_NE(read_text(dir_ / "sub" / "run.xdmf").find(">../run.h5:/particles/all/radius<"), std::string::npos);

  // Well-formed XML (python's parser, if there is a python3), and every grid resolves into the file
  // (if it has h5py).
  for (const char* py : {"python3", "/usr/bin/python3"}) {
    const std::string cmd = std::string(py) +
                            " -c \"import sys, xml.etree.ElementTree as E; r = E.parse(sys.argv[1]); " +
                            "sys.exit(len(r.getroot().findall('Domain/Grid/Grid')) != 4)\" " + file("run.xdmf");
    const int rc = run(cmd + " 2>/dev/null");
    if (rc == 127) continue;  // no such interpreter
    EXPECT_EQ(rc, 0) << cmd;
    break;
  }
  if (!python_with_h5py().empty() && fs::exists(check_script())) {
    const std::string cmd =
        python_with_h5py() + " " + check_script().string() + " --xdmf " + file("run.xdmf") + " " + path;
    EXPECT_EQ(run(cmd), 0) << cmd;
  }
}

// ---------------------------------------------------------------------------------------------

using H5mdReaderErrors = H5mdTest;

TEST_F(H5mdReaderErrors, NamesTheFileAndWhatIsMissing) {
  auto expect_error = [](const std::string& path, const std::string& what) {
    try {
      H5mdReader r(path);
      ADD_FAILURE() << "opened " << path;
    } catch (const ParameterError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  const std::string text = file("notes.h5");
  std::ofstream(text) << "this is not HDF5\n";
  expect_error(text, "not an HDF5 file");
  expect_error(file("absent.h5"), "no such file");

  const std::string plain = file("plain.h5");
  {
    const hid_t f = H5Fcreate(plain.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    const hid_t g = H5Gcreate2(f, "/data", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Gclose(g);
    H5Fclose(f);
  }
  expect_error(plain, "missing /h5md");

  // An H5MD file by another program.
  const std::string other = file("other.h5");
  {
    const hid_t f = H5Fcreate(other.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT);
    const hid_t h = H5Gcreate2(f, "/h5md", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const hid_t c = H5Gcreate2(h, "creator", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, 7);
    const hid_t s = H5Screate(H5S_SCALAR);
    const hid_t a = H5Acreate2(c, "name", t, s, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, t, "lammps");
    for (hid_t x : {a}) H5Aclose(x);
    H5Sclose(s);
    H5Tclose(t);
    H5Gclose(c);
    H5Gclose(h);
    H5Fclose(f);
  }
  expect_error(other, "lammps");
  EXPECT_THROW(write_xdmf(plain, file("plain.xdmf")), ParameterError);
  EXPECT_THROW(export_lammps_dump(plain, file("plain")), ParameterError);
  EXPECT_FALSE(fs::exists(file("plain.dump")));
}

// ---------------------------------------------------------------------------------------------

using ExportLammps = H5mdTest;

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> v;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) v.push_back(l);
  return v;
}

std::vector<double> numbers(const std::string& line) {
  std::vector<double> v;
  std::istringstream in(line);
  for (double d; in >> d;) v.push_back(d);
  return v;
}

TEST_F(ExportLammps, DumpAndContactsDumpReadBack) {
  const std::string path = file("run.h5");
  const std::size_t n = 5;
  write_run(path, n, 3, 4);
  const std::string prefix = file("out/run");
  fs::create_directories(dir_ / "out");
  export_lammps_dump(path, prefix);

  // Particles: 3 snapshots of 5 atoms; header and the first row of every frame.
  const auto tops = H5mdReader(path).box_tops();
  const auto lines = split_lines(read_text(prefix + ".dump"));
  ASSERT_EQ(lines.size(), 3u * (11 + n));
  EXPECT_EQ(count_of(read_text(prefix + ".dump"), "ITEM: TIMESTEP"), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    SCOPED_TRACE("frame " + std::to_string(k));
    const Frame f = make_frame(static_cast<std::int64_t>(k), n);
    EXPECT_EQ(lines[k * (11 + n)], "ITEM: TIME");  // first, as LAMMPS' dump_modify time writes it
    EXPECT_EQ(numbers(lines[k * (11 + n) + 1]), (std::vector<double>{f.time}));
    const std::size_t b = k * (11 + n) + 2;
    EXPECT_EQ(lines[b], "ITEM: TIMESTEP");
    EXPECT_EQ(lines[b + 1], std::to_string(f.step));
    EXPECT_EQ(lines[b + 2], "ITEM: NUMBER OF ATOMS");
    EXPECT_EQ(lines[b + 3], "5");
    EXPECT_EQ(lines[b + 4], "ITEM: BOX BOUNDS ff ff pp");
    EXPECT_EQ(numbers(lines[b + 5]), (std::vector<double>{0.0, 0.1}));
    EXPECT_EQ(numbers(lines[b + 6]), (std::vector<double>{0.0, tops[k]}));  // the frame's box top
    EXPECT_EQ(numbers(lines[b + 7]), (std::vector<double>{-0.01, 0.01}));
    EXPECT_EQ(lines[b + 8], "ITEM: ATOMS id type x y z vx vy vz radius omegaz");
    for (std::size_t i : {std::size_t{0}, n - 1}) {
      // id + 1, species + 1, exact doubles.
      EXPECT_EQ(numbers(lines[b + 9 + i]),
                (std::vector<double>{static_cast<double>(f.id[i] + 1), static_cast<double>(f.material[i] + 1), f.x[i],
                                     f.y[i], 0.0, f.vx[i], f.vy[i], 0.0, f.radius[i], f.w[i]}));
    }
  }

  // Contacts: 3 local snapshots with 2, 3, 4 entries; the last of each is the wall contact.
  const std::string ctext = read_text(prefix + ".contacts.dump");
  EXPECT_EQ(count_of(ctext, "ITEM: TIMESTEP"), 3u);
  EXPECT_EQ(count_of(ctext, "ITEM: ENTRIES id1 id2 wall fn ft delta"), 3u);
  const auto cl = split_lines(ctext);
  std::size_t b = 0;
  for (std::int64_t k = 0; k < 3; ++k) {
    SCOPED_TRACE("contacts of frame " + std::to_string(k));
    const Frame f = make_frame(k, n);
    ASSERT_LT(b + 11, cl.size());
    EXPECT_EQ(cl[b], "ITEM: TIME");
    b += 2;
    EXPECT_EQ(cl[b], "ITEM: TIMESTEP");
    EXPECT_EQ(cl[b + 1], std::to_string(f.step));
    EXPECT_EQ(cl[b + 2], "ITEM: NUMBER OF ENTRIES");
    EXPECT_EQ(cl[b + 3], std::to_string(f.contacts.size()));
    EXPECT_EQ(cl[b + 4], "ITEM: BOX BOUNDS ff ff pp");
    EXPECT_EQ(cl[b + 8], "ITEM: ENTRIES id1 id2 wall fn ft delta");
    for (std::size_t c = 0; c < f.contacts.size(); ++c) {
      const auto& e = f.contacts[c];
      EXPECT_EQ(numbers(cl[b + 9 + c]), (std::vector<double>{static_cast<double>(e.i + 1), static_cast<double>(e.j + 1),
                                                             e.wall ? 1.0 : 0.0, e.fn, e.ft, e.delta}));
    }
    EXPECT_TRUE(f.contacts.back().wall);
    b += 9 + f.contacts.size();
  }
  EXPECT_EQ(b, cl.size());

  // Refuses to overwrite, naming the file, and leaves it untouched.
  const std::string before = read_text(prefix + ".dump");
  try {
    export_lammps_dump(path, prefix);
    FAIL() << "overwrote " << prefix << ".dump";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find(prefix + ".dump"), std::string::npos) << e.what();
  }
  EXPECT_EQ(read_text(prefix + ".dump"), before);
  // Only the contacts dump in the way: also refused, and nothing written.
  fs::rename(prefix + ".dump", file("moved.dump"));
  EXPECT_THROW(export_lammps_dump(path, prefix), ParameterError);
  EXPECT_FALSE(fs::exists(prefix + ".dump"));
}

}  // namespace
}  // namespace qs
