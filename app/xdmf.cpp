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

#include "app/h5md_hdf5.h"
#include "app/h5md_layout.h"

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

/// `id` owned, or std::runtime_error(what) if it is invalid.
h5::Handle own_or(hid_t id, h5::Handle::Closer close, const std::string& what) {
  if (id < 0) throw std::runtime_error(what);
  return h5::Handle(id, close);
}

constexpr const char* kConnectivity = "connectivity";  // the sidecar data file's own dataset

void check(herr_t r, const std::string& what) {
  if (r < 0) throw std::runtime_error(what);
}

/// The virtual datasets: one per frame and series, each mapping row k of the run file's dataset.
void write_vds_file(const std::string& path, const std::string& source, std::size_t n, const std::vector<double>& times,
                    std::size_t rows, bool velocities) {
  h5::QuietErrors quiet;

  const std::string what = path + ": cannot write the XDMF data file";
  const h5::Handle file = own_or(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose, what);
  {
    std::vector<std::uint32_t> conn(n);
    std::iota(conn.begin(), conn.end(), 0u);
    const hsize_t dims[1] = {n};
    const h5::Handle sp = own_or(H5Screate_simple(1, dims, nullptr), H5Sclose, what);
    const h5::Handle d =
        own_or(H5Dcreate2(file.get(), kConnectivity, H5T_STD_U32LE, sp.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
               H5Dclose, what);
    check(H5Dwrite(d.get(), H5T_NATIVE_UINT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, conn.data()), what);
  }
  struct SeriesDef {
    const char* group;
    std::string dataset;
    bool vector;
  };
  std::vector<SeriesDef> defs{{layout::kPosition, layout::path::value(layout::path::position), true}};
  if (velocities) {
    defs.push_back({layout::kVelocity, layout::path::value(layout::path::velocity), true});
    defs.push_back({layout::kAngularVelocity, layout::path::value(layout::path::angular_velocity), false});
  }
  for (const auto& s : defs) {
    const h5::Handle g = own_or(H5Gcreate2(file.get(), s.group, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose, what);
    const int rank = s.vector ? 2 : 1;
    const hsize_t vdims[2] = {n, 2};
    const hsize_t sdims[3] = {rows, n, 2};
    const h5::Handle vspace = own_or(H5Screate_simple(rank, vdims, nullptr), H5Sclose, what);
    const h5::Handle sspace = own_or(H5Screate_simple(rank + 1, sdims, nullptr), H5Sclose, what);
    for (std::size_t k = 0; k < times.size(); ++k) {
      const hsize_t start[3] = {k, 0, 0}, count[3] = {1, n, 2};
      check(H5Sselect_hyperslab(sspace.get(), H5S_SELECT_SET, start, nullptr, count, nullptr), what);
      const h5::Handle dcpl = own_or(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, what);
      check(H5Pset_virtual(dcpl.get(), vspace.get(), source.c_str(), s.dataset.c_str(), sspace.get()), what);
      const std::string name = std::to_string(k);
      own_or(H5Dcreate2(g.get(), name.c_str(), H5T_IEEE_F64LE, vspace.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
             H5Dclose, what);
    }
  }
  check(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), what);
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
  auto attribute = [](const char* name, const char* type, const std::string& data) {
    return "    <Attribute Name=\"" + std::string(name) + "\" AttributeType=\"" + type + "\" Center=\"Node\">" + data +
           "</Attribute>\n";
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
         item(vds, layout::join({kConnectivity}), false, "UInt", 4) + "</Topology>\n";
    x += "    <Geometry GeometryType=\"XY\">" + item(vds, layout::join({layout::kPosition, K}), true) + "</Geometry>\n";
    if (velocities) {
      x += attribute(layout::kVelocity, "Vector", item(vds, layout::join({layout::kVelocity, K}), true));
      x += attribute(layout::kAngularVelocity, "Scalar", item(vds, layout::join({layout::kAngularVelocity, K}), false));
    }
    x += attribute(layout::kRadius, "Scalar", item(h5, layout::path::radius, false));
    x += attribute(layout::kSpecies, "Scalar", item(h5, layout::path::species, false, "Int", 4));
    x += attribute(layout::kId, "Scalar", item(h5, layout::path::id, false, "UInt", 4));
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
