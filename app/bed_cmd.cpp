// `quicksand bed`: prepare (or reuse) the settled bed of a scene, and say where its surface is.
#include <cstdio>

#include "app/bed_prep.h"
#include "app/cmd_util.h"
#include "app/commands.h"
#include "app/estimate.h"
#include "app/faults.h"
#include "app/scene.h"
#include "sim/bed.h"

namespace qs {

int cmd_bed(const RunOptions& o) {
  install_signal_handlers();
  std::string source, text;
  const Scene s = resolve_scene(o, source, text);
  // everything checked before any work: the cache can be written, the work fits
  check_writable_folder(s.settle_cache, "settle.cache");
  const WorkEstimate est = estimate_work(s, false, source);
  check_work(est, o.force);
  std::printf("%s\n", est.text().c_str());
  const auto t0 = Clock::now();
  const PreparedBed b = prepare_bed(s, [](const std::string& m) {
    std::printf("%s\n", m.c_str());
    std::fflush(stdout);
  });
  const double R = 0.5 * s.intruder_d();
  const double y0 = intruder_release_height(b.particles, 0.5 * s.bed_width, R);
  std::printf(
      "bed %s: %zu particles at rho_p = %.4g kg/m^3, %s; free surface z_s = %.5f m (intruder release at %.5f m); "
      "top-layer mean over +-2 d_p %.5f m%s; %.1f s\n",
      b.key.c_str(), b.particles.size(), b.density, b.report.settled ? "settled" : "NOT settled", y0 - R, y0,
      surface_top_mean(b.particles, 0.5 * s.bed_width, 2 * s.bed_diameter, s.bed_diameter),
      b.surface_shift != 0 ? (", re-equilibration moved the surface by " + g4(1e3 * b.surface_shift) + " mm").c_str()
                           : "",
      seconds_since(t0));
  return 0;
}

}  // namespace qs
