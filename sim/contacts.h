#pragma once
// The contact list: which pairs and particle-wall pairs may touch, and their history.
//
// Design note. The ContactList owns
//   - the pair list, a half list in CSR form: row i (slot i) holds the partners j of the pairs
//     whose distance was below r_i + r_j + skin at the last build (each pair once);
//   - the near-wall list, (slot, wall) pairs packed as slot * nwalls + wall;
//   - the per-contact history as named arrays (ContactHistory: tangential, rolling), one entry
//     per pair-list entry and one per (slot, wall);
//   - a reverse index of the pair list (for each slot, the entries in which it is the partner j,
//     in row order), which the threaded force gather uses to sum each particle's forces in the
//     same order the one-thread kernel does.
// It rebuilds from a new list carrying each pair's history (replace_pairs), follows a reorder
// of the slots (permute_walls; pair rows are rebuilt in the new slots), and hands out every
// touching contact with one touch test (for_each_touching: energy, contact counts and contact
// output all use it, the kernels use the same formulas). It saves and loads its own state
// (visit_state). The history is antisymmetric: a pair stored as (j, i) instead of (i, j) has
// the same tangential history (it is along t = perp(n) and n flips with the order) and the
// opposite rolling history.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <tuple>
#include <vector>

#include "sim/core.h"
#include "sim/particles.h"
#include "sim/walls.h"

namespace qs {

/// Contact history of one particle pair, by persistent ids (id_a < id_b); xi_r oriented a -> b.
template <class T>
struct PairHistory {
  std::uint32_t id_a, id_b;
  T xi, xi_r;  // tangential and rolling displacement, m
  bool operator==(const PairHistory&) const = default;
};

/// Contact history of one particle-wall pair, by persistent id and wall index.
template <class T>
struct WallHistory {
  std::uint32_t id, wall;
  T xi, xi_r;  // tangential and rolling displacement, m
  bool operator==(const WallHistory&) const = default;
};

/// Per-contact history, named arrays of one length (the entries of the list it belongs to).
template <class T>
struct ContactHistory {
  std::vector<T> tangential;  // tangential spring displacement xi along t, m, [entries]
  std::vector<T> rolling;     // rolling displacement xi_r, m, [entries]; empty when rolling is off

  void assign(std::size_t n, bool with_rolling) {
    tangential.assign(n, T(0));
    rolling.assign(with_rolling ? n : 0, T(0));
  }
  void reset(std::size_t k) {
    tangential[k] = 0;
    if (!rolling.empty()) rolling[k] = 0;
  }
};

/// One touching contact as for_each_touching hands it out.
template <class T>
struct Touch {
  std::size_t i;  // slot of the particle
  std::size_t j;  // slot of the partner particle, or the wall index
  bool wall;      // particle-wall contact
  std::size_t k;  // index into the history: pair-list entry, or slot * nwalls + wall
  T delta;        // overlap, m (> 0)
  T reff;         // effective radius R* = r_i r_j / (r_i + r_j), m (wall: r_i)
};

template <int D, class T>
class ContactList {
 public:
  /// An empty list for n slots and nwalls walls.
  void init(std::size_t n, std::size_t nwalls, bool rolling);

  // the pair list
  const std::vector<std::uint32_t>& start() const { return start_; }      // [N+1]
  const std::vector<std::uint32_t>& partner() const { return partner_; }  // [pairs]
  std::size_t num_pairs() const { return partner_.size(); }
  ContactHistory<T>& pair_history() { return pair_; }  // [pairs]
  const ContactHistory<T>& pair_history() const { return pair_; }
  // reverse index: entries rev_entry[rev_start[j] .. rev_start[j+1]) are the pairs (row
  // rev_row, entry rev_entry) in which slot j is the partner, by increasing row
  const std::vector<std::uint32_t>& rev_start() const { return rev_start_; }  // [N+1]
  const std::vector<std::uint32_t>& rev_entry() const { return rev_entry_; }  // [pairs]
  const std::vector<std::uint32_t>& rev_row() const { return rev_row_; }      // [pairs]

  // the near-wall list
  const std::vector<std::uint32_t>& near_wall() const { return near_wall_; }  // slot * nwalls + wall
  ContactHistory<T>& wall_history() { return wall_; }                         // [N * nwalls]
  const ContactHistory<T>& wall_history() const { return wall_; }
  std::size_t num_walls() const { return nwalls_; }

  std::int64_t builds() const { return builds_; }
  std::size_t memory_bytes() const {
    std::size_t b = 0;
    for (const auto* v : {&start_, &partner_, &rev_start_, &rev_entry_, &rev_row_, &near_wall_})
      b += v->capacity() * sizeof(std::uint32_t);
    for (const auto* v : {&pair_.tangential, &pair_.rolling, &wall_.tangential, &wall_.rolling})
      b += v->capacity() * sizeof(T);
    return b;
  }

  /// Takes a new pair list in the slots after a reorder; old_of_new maps new slots to the slots
  /// of the current list (identity without reorder). Each pair keeps its history.
  void replace_pairs(std::vector<std::uint32_t> start, std::vector<std::uint32_t> partner,
                     const std::vector<std::uint32_t>& old_of_new);
  /// Moves the wall history along with a reorder of the slots (new slot -> old slot).
  void permute_walls(const std::vector<std::uint32_t>& old_of_new);
  /// New near-wall list: (i, k) is in it when near(i, k); the history of the others is cleared.
  /// Counts a build.
  template <class Near>
  void rebuild_walls(std::size_t n, Near&& near) {
    near_wall_.clear();
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t k = 0; k < nwalls_; ++k) {
        if (near(i, k))
          near_wall_.push_back(static_cast<std::uint32_t>(i * nwalls_ + k));
        else
          wall_.reset(i * nwalls_ + k);
      }
    ++builds_;
  }

  /// Calls f(Touch) for every touching pair (rows in order, entries in order) and then every
  /// touching particle-wall pair (near-wall list in order). Touch test: |x_i - x_j| < r_i + r_j;
  /// for a wall, r_i - distance > 0.
  template <class F>
  void for_each_touching(const Particles<D, T>& p, const std::vector<Wall<D>>& walls, F&& f) const {
    const std::size_t n = p.size();
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t k = start_[i]; k < start_[i + 1]; ++k) {
        const std::uint32_t j = partner_[k];
        const T dx = p.x[0][i] - p.x[0][j], dy = p.x[1][i] - p.x[1][j], rs = p.radius[i] + p.radius[j];
        const T r2 = dx * dx + dy * dy;
        if (r2 >= rs * rs) continue;
        f(Touch<T>{i, j, false, k, rs - std::sqrt(r2), p.radius[i] * p.radius[j] / rs});
      }
    for (const std::uint32_t packed : near_wall_) {
      const std::size_t i = packed / nwalls_, w = packed % nwalls_;
      const T delta = p.radius[i] - walls[w].distance(p.x[0][i], p.x[1][i]);
      if (delta <= 0) continue;
      f(Touch<T>{i, w, true, packed, delta, p.radius[i]});
    }
  }

  /// Every non-zero pair history by ids, sorted by (id_a, id_b); id = persistent id per slot.
  std::vector<PairHistory<T>> pair_histories(const std::vector<std::uint32_t>& id) const;
  /// Sets the history of the listed pairs that are in the list now; others are ignored.
  void set_pair_histories(const std::vector<PairHistory<T>>& h, const std::vector<std::uint32_t>& id);
  std::vector<WallHistory<T>> wall_histories(const std::vector<std::uint32_t>& id) const;
  void set_wall_histories(const std::vector<WallHistory<T>>& h, const std::vector<std::uint32_t>& id);

  /// The saved state, field by field: v(name, field). The reverse index is derived, not saved.
  template <class V>
  void visit_state(V& v) {
    visit_impl(*this, v);
  }
  template <class V>
  void visit_state(V& v) const {
    visit_impl(*this, v);
  }
  /// After loading: checks that the state fits n slots (throws ParameterError naming what does
  /// not) and re-derives the reverse index.
  void after_load(std::size_t n);

 private:
  template <class Self, class V>
  static void visit_impl(Self& s, V& v) {
    v("pair_list.start", s.start_);
    v("pair_list.partner", s.partner_);
    v("near_wall", s.near_wall_);
    v("pair_history.tangential", s.pair_.tangential);
    v("pair_history.rolling", s.pair_.rolling);
    v("wall_history.tangential", s.wall_.tangential);
    v("wall_history.rolling", s.wall_.rolling);
    v("builds", s.builds_);
  }
  void build_reverse_index();

  std::size_t nwalls_ = 0;
  bool rolling_ = false;
  std::vector<std::uint32_t> start_, partner_;
  ContactHistory<T> pair_;
  std::vector<std::uint32_t> rev_start_, rev_entry_, rev_row_;
  std::vector<std::uint32_t> near_wall_;
  ContactHistory<T> wall_;
  std::int64_t builds_ = 0;
};

extern template class ContactList<2, double>;
extern template class ContactList<2, float>;

}  // namespace qs
