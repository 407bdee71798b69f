#pragma once
// Neighbour search: the cell grid, the reorder of slots by cell, and the half list of pairs
// within reach.
//
// Design note: particles up to large_radius_factor times the median radius are binned in a grid
// of cells of side >= 2 r_small_max + skin; a pair of them is within reach only if their cells
// are the same or adjacent, so each small particle scans its own cell (j > i) and the forward
// cells E, NW, N, NE (a half stencil: each pair once). Large particles (the intruder) are
// searched outside the grid: each scans every cell its reach covers, and the other large ones.
// The grid is coarsened when a runaway particle would make it huge (still correct, slower).
// Reordering sorts slots by cell with a counting sort (large particles last), so the order is
// deterministic and partners j of a slot are mostly near it in memory. This is the only place
// that knows about cells; the ContactList owns the resulting list and its history.

#include <cstdint>
#include <vector>

#include "sim/particles.h"

namespace qs {

template <class T>
class NeighbourSearch {
 public:
  /// Classifies the particles by radius (large: r > factor * median radius).
  void classify(const std::vector<T>& radius, double large_radius_factor);
  /// Follows a reorder of the slots (new slot -> old slot) and a load by id.
  void permute(const std::vector<std::uint32_t>& old_of_new);
  bool large(std::size_t i) const { return large_[i] != 0; }
  std::size_t memory_bytes() const {
    return large_.capacity() + (cell_of_.capacity() + cell_start_.capacity() + cell_list_.capacity()) * 4;
  }

  /// Lays the grid over the particles' bounding box for this build.
  void lay_grid(const Particles<2, T>& p, T skin);
  /// The permutation (new slot -> old slot) that sorts slots by cell, large particles last.
  std::vector<std::uint32_t> cell_order(const Particles<2, T>& p);
  /// The half list (CSR) of the pairs with |x_i - x_j| < r_i + r_j + skin, on the laid grid.
  void half_list(const Particles<2, T>& p, T skin, std::vector<std::uint32_t>& start,
                 std::vector<std::uint32_t>& partner, std::size_t expected_pairs);

 private:
  std::size_t cell_coord(const Particles<2, T>& p, std::size_t i, int d) const;
  std::size_t cell_index(const Particles<2, T>& p, std::size_t i) const {
    return cell_coord(p, i, 0) + nc_[0] * cell_coord(p, i, 1);
  }

  std::vector<std::uint8_t> large_;                              // [N] 1 if searched outside the cell grid
  T r_small_max_ = 0;                                            // largest radius binned in the grid, m
  T lo_[2]{}, h_ = 0;                                            // grid origin and cell side, m
  std::size_t nc_[2]{}, ncell_ = 0;                              // cells per axis, in all
  std::vector<std::uint32_t> cell_of_, cell_start_, cell_list_;  // scratch
};

extern template class NeighbourSearch<double>;
extern template class NeighbourSearch<float>;

}  // namespace qs
