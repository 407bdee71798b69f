// `quicksand export`: a result file in other tools' formats (the writers are app/export*.cpp),
// or its kinematics as a CSV table.
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "app/cmd_util.h"
#include "app/commands.h"
#include "app/export.h"
#include "app/export_mda.h"
#include "app/faults.h"
#include "app/h5md.h"
#include "sim/core.h"

namespace qs {

namespace {

// The intruder's kinematics, one row per sample, every number at full precision.
void export_kinematics_csv(const std::string& h5, const std::string& out) {
  refuse_existing_output(out);
  const auto samples = H5mdReader(h5).samples();
  if (samples.empty()) throw ParameterError(h5 + ": holds no kinematics samples");
  std::string t = "step,t (s),depth (m),velocity (m/s),acceleration (m/s^2),resistance (N),contacts\n";
  for (const KinematicsSample& k : samples)
    t += std::to_string(k.step) + "," + full(k.time) + "," + full(k.depth) + "," + full(k.velocity) + "," +
         full(k.acceleration) + "," + full(k.force) + "," + std::to_string(k.contacts) + "\n";
  write_text_file(out, t);
}

}  // namespace

int cmd_export(const FileOptions& o) {
  install_signal_handlers();
  if (o.format != "lammps-dump" && o.format != "lammps-data" && o.format != "mdanalysis" && o.format != "csv")
    throw ParameterError("--format '" + o.format +
                         "' is not supported; allowed: lammps-dump, lammps-data, mdanalysis, csv");
  if (o.frame != -1 && o.format != "lammps-data") throw ParameterError("--frame is for --format lammps-data only");
  const std::string file = run_file_of(o.file);  // an output folder: its run.h5
  std::string prefix = o.out;
  if (prefix.empty()) {
    prefix = file;
    if (prefix.size() > 3 && prefix.substr(prefix.size() - 3) == ".h5") prefix.resize(prefix.size() - 3);
  }
  if (o.format == "lammps-data")
    return replacing(o.overwrite, {prefix + ".data"}, [&] {
      const std::int64_t k = export_lammps_data(file, prefix + ".data", o.frame);
      std::printf("wrote %s.data (frame %lld; LAMMPS: units si, dimension 2, atom_style sphere)\n", prefix.c_str(),
                  static_cast<long long>(k));
      return 0;
    });
  if (o.format == "mdanalysis")
    return replacing(o.overwrite, {prefix + ".h5md"}, [&] {
      export_mdanalysis(file, prefix + ".h5md");
      std::printf("wrote %s.h5md (H5MD for MDAnalysis: 3D with z = 0, nm, ps)\n", prefix.c_str());
      return 0;
    });
  if (o.format == "csv")
    return replacing(o.overwrite, {prefix + ".csv"}, [&] {
      export_kinematics_csv(file, prefix + ".csv");
      std::printf("wrote %s.csv (the intruder's kinematics: t, depth, velocity, acceleration, resistance)\n",
                  prefix.c_str());
      return 0;
    });
  return replacing(o.overwrite, {prefix + ".dump", prefix + ".contacts.dump"}, [&] {
    export_lammps_dump(file, prefix);
    std::printf("wrote %s.dump and %s.contacts.dump\n", prefix.c_str(), prefix.c_str());
    return 0;
  });
}

}  // namespace qs
