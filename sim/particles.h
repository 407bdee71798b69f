#pragma once
// Particle store: structure of arrays.
//
// Design note: every per-particle field of the state is its own contiguous std::vector, indexed
// by the particle's current slot i in [0, N). Slots are reordered by cell from time to time (for cache
// locality); `id` is the persistent identity that survives reordering. Hot loops touch only the
// arrays they need. Units are SI; shapes are [N] or [D][N] / [R][N] with R = rot_dof<D>.

#include <array>
#include <cstdint>
#include <vector>

#include "sim/core.h"

namespace qs {

/// What the contact kernels read of a particle, packed into one 64-byte cache line (double):
/// gathering partner j then costs one line instead of one per field. Written by the first
/// integrate stage each step from the state arrays; velocities are the predicted v(t + dt).
template <class T>
struct alignas(8 * sizeof(T)) KernelParticle {
  T x, y;       // position, m
  T vx, vy, w;  // predicted velocity, m/s, and angular velocity, rad/s
  T r;          // radius, m
  T im;         // inverse mass, 1/kg
  std::uint32_t type;
};

/// Force and torque accumulated on a particle in a step (N, N, N m), packed for the same reason.
template <class T>
struct alignas(4 * sizeof(T)) ForceAcc {
  T fx, fy, tq, pad;
};

template <int D, class T>
struct Particles {
  static constexpr int R = rot_dof<D>;
  using Field = std::vector<T>;

  std::vector<std::uint32_t> id;   // persistent id, [N]
  std::vector<std::uint8_t> type;  // material index, [N]
  Field radius;                    // m, [N]
  Field mass;                      // kg, [N] (sphere: 4/3 pi r^3 rho, also in 2D)
  Field inv_mass;                  // 1/kg, [N]
  Field inv_inertia;               // 1/(kg m^2), [N] (sphere: I = 2/5 m r^2)
  std::array<Field, D> x;          // position, m, [D][N]
  std::array<Field, D> v;          // velocity, m/s, [D][N]
  std::array<Field, R> w;          // angular velocity, rad/s, [R][N]
  std::array<Field, D> x_build;    // position at the last neighbour-list build, m, [D][N]

  std::size_t size() const { return id.size(); }

  void resize(std::size_t n) {
    id.resize(n);
    type.resize(n);
    for (Field* p : {&radius, &mass, &inv_mass, &inv_inertia}) p->resize(n);
    for (int d = 0; d < D; ++d)
      for (Field* p : {&x[d], &v[d], &x_build[d]}) p->resize(n);
    for (int r = 0; r < R; ++r)
      for (Field* p : {&w[r]}) p->resize(n);
  }

  /// The saved state, field by field: v(name, field). The other fields (type, radius, mass,
  /// inverse mass and inertia) follow from the spec by id, so a World rebuilt from the same spec
  /// re-derives them after a load (World::load).
  template <class V>
  void visit_state(V& v) {
    visit_impl(*this, v);
  }
  template <class V>
  void visit_state(V& v) const {
    visit_impl(*this, v);
  }

  /// Applies new_slot -> old_slot permutation `perm` to every field.
  void permute(const std::vector<std::uint32_t>& perm) {
    auto apply = [&](auto& vec) {
      auto tmp = vec;
      for (std::size_t i = 0; i < perm.size(); ++i) vec[i] = tmp[perm[i]];
    };
    apply(id);
    apply(type);
    for (Field* p : {&radius, &mass, &inv_mass, &inv_inertia}) apply(*p);
    for (int d = 0; d < D; ++d)
      for (Field* p : {&x[d], &v[d], &x_build[d]}) apply(*p);
    for (int r = 0; r < R; ++r)
      for (Field* p : {&w[r]}) apply(*p);
  }

 private:
  template <class Self, class V>
  static void visit_impl(Self& s, V& v) {
    static constexpr const char* kx[] = {"x[0]", "x[1]", "x[2]"};
    static constexpr const char* kv[] = {"v[0]", "v[1]", "v[2]"};
    static constexpr const char* kb[] = {"x_build[0]", "x_build[1]", "x_build[2]"};
    static constexpr const char* kw[] = {"w[0]", "w[1]", "w[2]"};
    v("id", s.id);
    for (int d = 0; d < D; ++d) {
      v(kx[d], s.x[d]);
      v(kv[d], s.v[d]);
      v(kb[d], s.x_build[d]);
    }
    for (int r = 0; r < R; ++r) v(kw[r], s.w[r]);
  }
};

}  // namespace qs
