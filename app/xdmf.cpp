#include "app/xdmf.h"

#include <hdf5.h>
#include <unistd.h>

#include <array>
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <stdexcept>
#include <system_error>

namespace qs {

namespace {

std::string fmt_double(double v) {
  std::array<char, 64> buf{};
  auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), r.ptr);
}

std::string xml_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

/// `target` as `from_file` should name it: relative to from_file's folder.
std::string relative_to(const std::string& target, const std::string& from_file) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path t = fs::absolute(target, ec).lexically_normal();
  if (ec) return target;
  const fs::path dir = fs::absolute(from_file, ec).lexically_normal().parent_path();
  if (ec) return t.string();
  const fs::path rel = t.lexically_proximate(dir);
  return rel.empty() ? t.string() : rel.string();
}

/// Closes an hid_t with its closer when it goes out of scope; throws if the id is invalid.
struct Id {
  hid_t id;
  herr_t (*close)(hid_t);
  Id(hid_t i, herr_t (*c)(hid_t), const std::string& what) : id(i), close(c) {
    if (id < 0) throw std::runtime_error(what);
  }
  ~Id() {
    if (id >= 0) close(id);
  }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
};

void check(herr_t r, const std::string& what) {
  if (r < 0) throw std::runtime_error(what);
}

/// The virtual datasets: one per frame and series, each mapping row k of the run file's dataset.
void write_vds_file(const std::string& path, const std::string& source, std::size_t n, const std::vector<double>& times,
                    std::size_t rows, bool velocities) {
  H5E_auto2_t func = nullptr;
  void* data = nullptr;
  H5Eget_auto2(H5E_DEFAULT, &func, &data);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  struct Restore {
    H5E_auto2_t f;
    void* d;
    ~Restore() { H5Eset_auto2(H5E_DEFAULT, f, d); }
  } restore{func, data};

  const std::string what = path + ": cannot write the XDMF data file";
  Id file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose, what);
  {
    std::vector<std::uint32_t> conn(n);
    std::iota(conn.begin(), conn.end(), 0u);
    const hsize_t dims[1] = {n};
    Id sp(H5Screate_simple(1, dims, nullptr), H5Sclose, what);
    Id d(H5Dcreate2(file.id, "/connectivity", H5T_STD_U32LE, sp.id, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose,
         what);
    check(H5Dwrite(d.id, H5T_NATIVE_UINT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, conn.data()), what);
  }
  struct SeriesDef {
    const char* group;
    const char* dataset;
    bool vector;
  };
  std::vector<SeriesDef> defs{{"position", "/particles/all/position/value", true}};
  if (velocities) {
    defs.push_back({"velocity", "/particles/all/velocity/value", true});
    defs.push_back({"angular_velocity", "/particles/all/angular_velocity/value", false});
  }
  for (const auto& s : defs) {
    Id g(H5Gcreate2(file.id, s.group, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose, what);
    const int rank = s.vector ? 2 : 1;
    const hsize_t vdims[2] = {n, 2};
    const hsize_t sdims[3] = {rows, n, 2};
    Id vspace(H5Screate_simple(rank, vdims, nullptr), H5Sclose, what);
    Id sspace(H5Screate_simple(rank + 1, sdims, nullptr), H5Sclose, what);
    for (std::size_t k = 0; k < times.size(); ++k) {
      const hsize_t start[3] = {k, 0, 0}, count[3] = {1, n, 2};
      check(H5Sselect_hyperslab(sspace.id, H5S_SELECT_SET, start, nullptr, count, nullptr), what);
      Id dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, what);
      check(H5Pset_virtual(dcpl.id, vspace.id, source.c_str(), s.dataset, sspace.id), what);
      const std::string name = std::to_string(k);
      Id d(H5Dcreate2(g.id, name.c_str(), H5T_IEEE_F64LE, vspace.id, H5P_DEFAULT, dcpl.id, H5P_DEFAULT), H5Dclose,
           what);
    }
  }
  check(H5Fflush(file.id, H5F_SCOPE_GLOBAL), what);
}

/// Replaces `target` by `tmp` (rename), removing tmp on failure.
void move_into_place(const std::string& tmp, const std::string& target) {
  std::error_code ec;
  std::filesystem::rename(tmp, target, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw std::runtime_error(target + ": cannot rename the XDMF sidecar into place: " + ec.message());
  }
}

}  // namespace

std::string xdmf_data_path(const std::string& xdmf_path) { return xdmf_path + ".h5"; }

void write_xdmf_files(const std::string& h5_path, const std::string& xdmf_path, std::size_t n,
                      const std::vector<double>& times, std::size_t rows_on_disk, bool velocities) {
  const std::string data_path = xdmf_data_path(xdmf_path);
  const std::string h5 = xml_escape(relative_to(h5_path, xdmf_path));
  const std::string vds = xml_escape(relative_to(data_path, xdmf_path));
  const std::string N = std::to_string(n);
  const std::size_t rows = std::max(rows_on_disk, times.size());

  const std::string suffix = ".tmp" + std::to_string(::getpid());
  try {
    write_vds_file(data_path + suffix, relative_to(h5_path, data_path), n, times, rows, velocities);
  } catch (...) {
    std::remove((data_path + suffix).c_str());
    throw;
  }

  auto item = [&](const std::string& file, const std::string& dset, bool vec, const char* type = "Float",
                  int precision = 8) {
    return std::string("<DataItem Dimensions=\"") + N + (vec ? " 2" : "") + "\" NumberType=\"" + type +
           "\" Precision=\"" + std::to_string(precision) + "\" Format=\"HDF\">" + file + ":" + dset + "</DataItem>";
  };
  std::string x;
  x.reserve(1024 + times.size() * 1400);
  x += "<?xml version=\"1.0\" ?>\n";
  x += "<!-- quicksand particles (docs/interop.md): ParaView's default reader opens it; data in " + vds + " and " + h5 +
       " -->\n";
  x += "<Xdmf Version=\"3.0\">\n <Domain>\n";
  x += "  <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t k = 0; k < times.size(); ++k) {
    const std::string K = std::to_string(k);
    x += "   <Grid Name=\"frame" + K + "\" GridType=\"Uniform\">\n";
    x += "    <Time Value=\"" + fmt_double(times[k]) + "\"/>\n";
    x += "    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" + N + "\" NodesPerElement=\"1\">" +
         item(vds, "/connectivity", false, "UInt", 4) + "</Topology>\n";
    x += "    <Geometry GeometryType=\"XY\">" + item(vds, "/position/" + K, true) + "</Geometry>\n";
    if (velocities) {
      x += "    <Attribute Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\">" +
           item(vds, "/velocity/" + K, true) + "</Attribute>\n";
      x += "    <Attribute Name=\"angular_velocity\" AttributeType=\"Scalar\" Center=\"Node\">" +
           item(vds, "/angular_velocity/" + K, false) + "</Attribute>\n";
    }
    x += "    <Attribute Name=\"radius\" AttributeType=\"Scalar\" Center=\"Node\">" +
         item(h5, "/particles/all/radius", false) + "</Attribute>\n";
    x += "    <Attribute Name=\"species\" AttributeType=\"Scalar\" Center=\"Node\">" +
         item(h5, "/particles/all/species", false, "Int", 4) + "</Attribute>\n";
    x += "    <Attribute Name=\"id\" AttributeType=\"Scalar\" Center=\"Node\">" +
         item(h5, "/particles/all/id", false, "UInt", 4) + "</Attribute>\n";
    x += "   </Grid>\n";
  }
  x += "  </Grid>\n </Domain>\n</Xdmf>\n";

  const std::string tmp = xdmf_path + suffix;
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << x;
    out.close();
    if (!out) {
      std::remove(tmp.c_str());
      std::remove((data_path + suffix).c_str());
      throw std::runtime_error(xdmf_path + ": cannot write the XDMF sidecar (" + tmp + ")");
    }
  }
  move_into_place(data_path + suffix, data_path);
  move_into_place(tmp, xdmf_path);
}

}  // namespace qs
