#pragma once
// Plain snapshots of a run, the one thing the simulator hands to its sinks (HDF5 writer,
// renderer). Design note: a Frame is self-contained, double precision, ordered by persistent
// particle id (not by the simulator's internal slot order), so pictures and data made from the
// same Frame agree whatever the simulator does to its memory layout.

#include <cstdint>
#include <string>
#include <vector>

namespace qs {

/// One particle-particle or particle-wall contact of a frame, forces on particle `i`.
struct FrameContact {
  std::uint32_t i;  // particle id
  std::uint32_t j;  // particle id, or wall index when wall = true
  bool wall;
  double fn;     // normal force, N (>= 0, repulsive)
  double ft;     // tangential force along t = perp(n), N
  double delta;  // overlap, m
};

/// The intruder's kinematics at one instant. Depth and velocity are positive downwards.
struct KinematicsSample {
  std::int64_t step = 0;
  double time = 0;            // s since release
  double depth = 0;           // m below the free surface z_s (0 at release)
  double velocity = 0;        // m/s, downwards positive
  double acceleration = 0;    // m/s^2, downwards positive (total force / mass)
  double force = 0;           // resistance: upward component of the sum of contact forces, N
  std::int32_t contacts = 0;  // number of contacts of the intruder
};

struct Frame {
  std::int64_t step = 0;
  double time = 0;  // s
  // particles, ordered by id; shape [N]
  std::vector<std::uint32_t> id;
  std::vector<std::uint8_t> material;    // material index
  std::vector<double> radius;            // m
  std::vector<double> x, y;              // position, m (y up)
  std::vector<double> vx, vy;            // velocity, m/s
  std::vector<double> w;                 // angular velocity about the plane normal, rad/s
  std::vector<FrameContact> contacts;    // contacts of the step (empty if not recorded)
  KinematicsSample intruder;             // the intruder's state at this frame
  std::vector<double> wall_fx, wall_fy;  // force on each wall, N, shape [walls]
};

}  // namespace qs
