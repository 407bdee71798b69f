#pragma once
// The stages of one time step, in the order World::step runs them, and their wall-time table.
//
// Design note: Stage is the one list of stages. World::step runs a table of stage functions
// indexed by it, the timing table (StageTimes) is indexed by it, and the names printed in that
// table come from stage_name(), so a stage added here shows up everywhere without a second list.

#include <array>
#include <cstdint>

namespace qs {

enum class Stage : std::uint8_t {
  integrate,   // half kick v += dt/2 a, drift x += dt v; the kernels' view of the particles
  neighbours,  // rebuild the contact list when a particle moved more than skin/2 since the last build
  forces,      // body forces: gravity and optional background viscous damping
  contacts,    // particle-particle contact forces over the half list
  walls,       // particle-wall contact forces over the near-wall list
  integrate2,  // second half kick v += dt/2 a; non-finite check
  record,      // failure checks (overlap, energy growth)
};
inline constexpr int kNumStages = 7;
inline constexpr std::array<Stage, kNumStages> kStageOrder = {Stage::integrate, Stage::neighbours, Stage::forces,
                                                              Stage::contacts,  Stage::walls,      Stage::integrate2,
                                                              Stage::record};

constexpr const char* stage_name(Stage s) {
  switch (s) {
    case Stage::integrate:
      return "integrate";
    case Stage::neighbours:
      return "neighbours";
    case Stage::forces:
      return "forces";
    case Stage::contacts:
      return "contacts";
    case Stage::walls:
      return "walls";
    case Stage::integrate2:
      return "integrate2";
    case Stage::record:
      return "record";
  }
  return "?";
}
constexpr const char* stage_name(int s) { return stage_name(static_cast<Stage>(s)); }

struct StageTimes {
  std::array<double, kNumStages> seconds{};  // accumulated wall time per stage, s, indexed by Stage
  double& operator[](Stage s) { return seconds[static_cast<int>(s)]; }
  double operator[](Stage s) const { return seconds[static_cast<int>(s)]; }
  double total() const {
    double s = 0;
    for (double x : seconds) s += x;
    return s;
  }
};

}  // namespace qs
