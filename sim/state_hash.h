#pragma once
// The state hash: FNV-1a (64 bit) over the part of a World's state that determines the rest of its
// trajectory, in slot order: ids, positions, velocities, spins, and every tangential and rolling
// history of pairs and walls, and which particles sleep (frozen far field, only when it is on). Two worlds with equal
// hashes continue identically (up to a hash collision); the resume, output-on/off and pinned-reference tests compare
// it.
#include <cstdint>

#include "sim/world.h"

namespace qs {

namespace detail {
template <class V>
void fnv1a(std::uint64_t& h, const V& v) {
  qs::fnv1a(h, v.data(), v.size() * sizeof(v[0]));  // sim/core.h
}
}  // namespace detail

template <int D, class T>
std::uint64_t state_hash(const World<D, T>& w) {
  const auto& p = w.particles();
  const auto& c = w.contacts();
  std::uint64_t h = kFnv1aStart;
  detail::fnv1a(h, p.id);
  for (int d = 0; d < D; ++d) {
    detail::fnv1a(h, p.x[d]);
    detail::fnv1a(h, p.v[d]);
  }
  for (int r = 0; r < World<D, T>::R; ++r) detail::fnv1a(h, p.w[r]);
  detail::fnv1a(h, c.pair_history().tangential);
  detail::fnv1a(h, c.pair_history().rolling);  // rolling histories (empty without rolling)
  detail::fnv1a(h, c.wall_history().tangential);
  detail::fnv1a(h, c.wall_history().rolling);
  if (!w.asleep().empty()) detail::fnv1a(h, w.asleep());  // the frozen far field (only when on)
  return h;
}

}  // namespace qs
