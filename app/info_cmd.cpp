// `quicksand info`: a summary of a result file.
#include <algorithm>
#include <cstdio>

#include "app/commands.h"
#include "app/h5md.h"

namespace qs {

int cmd_info(const FileOptions& o) {
  const H5mdReader rd(o.file);
  const RunMeta m = rd.meta();
  const auto c = rd.counts();
  std::printf("%s: quicksand %s, %zu particles (intruder id %u), box %.4g x %.4g m, dt %.4g s, seed %llu\n",
              o.file.c_str(), m.code_version.c_str(), m.n_particles, m.intruder_id, m.box_width, m.box_height, m.dt,
              static_cast<unsigned long long>(m.seed));
  const auto times = rd.frame_times();
  std::printf("frames %lld (t = %.4g .. %.4g s), kinematics samples %lld, contacts %lld\n",
              static_cast<long long>(c.frames), times.empty() ? 0.0 : times.front(), times.empty() ? 0.0 : times.back(),
              static_cast<long long>(c.samples), static_cast<long long>(c.contacts));
  for (const auto& [k, v] : m.parameters)
    if (k == "name" || k == "intruder.zeta" || k == "intruder.psi" || k == "bed.count" || k == "contact.law")
      std::printf("  %s = %s\n", k.c_str(), v.c_str());
  const auto res = rd.result();
  if (res.empty())
    std::printf("no result: the run did not finish (killed?); the file holds everything up to its last flush\n");
  for (const auto& [k, v] : res)
    if (k.rfind("stage_seconds.", 0) != 0) std::printf("  result %s = %s\n", k.c_str(), v.c_str());
  const auto samples = rd.samples();
  if (!samples.empty()) {
    double zmax = 0, vmax = 0;
    for (const auto& k : samples) {
      zmax = std::max(zmax, k.depth);
      vmax = std::max(vmax, k.velocity);
    }
    std::printf("kinematics: last t = %.4g s, depth %.3f mm, v %.4f m/s; max depth %.3f mm, max speed %.4f m/s\n",
                samples.back().time, 1e3 * samples.back().depth, samples.back().velocity, 1e3 * zmax, vmax);
  }
  return 0;
}

}  // namespace qs
