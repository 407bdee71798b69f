// `quicksand export`: a result file in other tools' formats (the writers are app/export*.cpp).
#include <cstdio>

#include "app/commands.h"
#include "app/export.h"
#include "app/export_mda.h"
#include "app/faults.h"
#include "sim/core.h"

namespace qs {

int cmd_export(const FileOptions& o) {
  install_signal_handlers();
  if (o.format != "lammps-dump" && o.format != "lammps-data" && o.format != "mdanalysis")
    throw ParameterError("--format '" + o.format + "' is not supported; allowed: lammps-dump, lammps-data, mdanalysis");
  if (o.frame != -1 && o.format != "lammps-data") throw ParameterError("--frame is for --format lammps-data only");
  std::string prefix = o.out;
  if (prefix.empty()) {
    prefix = o.file;
    if (prefix.size() > 3 && prefix.substr(prefix.size() - 3) == ".h5") prefix.resize(prefix.size() - 3);
  }
  if (o.format == "lammps-data") {
    const std::int64_t k = export_lammps_data(o.file, prefix + ".data", o.frame);
    std::printf("wrote %s.data (frame %lld; LAMMPS: units si, dimension 2, atom_style sphere)\n", prefix.c_str(),
                static_cast<long long>(k));
  } else if (o.format == "mdanalysis") {
    export_mdanalysis(o.file, prefix + ".h5md");
    std::printf("wrote %s.h5md (H5MD for MDAnalysis: 3D with z = 0, nm, ps)\n", prefix.c_str());
  } else {
    export_lammps_dump(o.file, prefix);
    std::printf("wrote %s.dump and %s.contacts.dump\n", prefix.c_str(), prefix.c_str());
  }
  return 0;
}

}  // namespace qs
