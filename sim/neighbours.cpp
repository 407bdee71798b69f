#include "sim/neighbours.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace qs {

template <class T>
void NeighbourSearch<T>::classify(const std::vector<T>& radius, double large_radius_factor) {
  const std::size_t n = radius.size();
  std::vector<T> rs(radius);
  std::nth_element(rs.begin(), rs.begin() + rs.size() / 2, rs.end());
  const T median = rs[rs.size() / 2];
  large_.assign(n, 0);
  r_small_max_ = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (radius[i] > static_cast<T>(large_radius_factor) * median)
      large_[i] = 1;
    else
      r_small_max_ = std::max(r_small_max_, radius[i]);
  }
}

template <class T>
void NeighbourSearch<T>::permute(const std::vector<std::uint32_t>& old_of_new) {
  const std::vector<std::uint8_t> tmp = large_;
  for (std::size_t i = 0; i < old_of_new.size(); ++i) large_[i] = tmp[old_of_new[i]];
}

template <class T>
std::size_t NeighbourSearch<T>::cell_coord(const Particles<2, T>& p, std::size_t i, int d) const {
  return std::min(static_cast<std::size_t>((p.x[d][i] - lo_[d]) / h_), nc_[d] - 1);
}

template <class T>
void NeighbourSearch<T>::lay_grid(const Particles<2, T>& p, T skin) {
  const std::size_t n = p.size();
  T hi[2];
  for (int d = 0; d < 2; ++d) {
    lo_[d] = *std::min_element(p.x[d].begin(), p.x[d].end());
    hi[d] = *std::max_element(p.x[d].begin(), p.x[d].end());
  }
  h_ = std::max(T(2) * r_small_max_ + skin, std::numeric_limits<T>::min());
  auto count_cells = [&] {
    std::size_t total = 1;
    for (int d = 0; d < 2; ++d) {
      const double span = static_cast<double>(hi[d] - lo_[d]) / h_;
      nc_[d] = static_cast<std::size_t>(std::min(span, 1e9)) + 1;
      total *= nc_[d];
    }
    return total;
  };
  // a runaway particle must not blow up memory: coarsen the grid (correct, just slower)
  while (count_cells() > 4 * n + 1024) h_ *= 2;
  ncell_ = count_cells();
}

template <class T>
std::vector<std::uint32_t> NeighbourSearch<T>::cell_order(const Particles<2, T>& p) {
  const std::size_t n = p.size();
  std::vector<std::uint32_t> perm(n);  // new slot -> old slot
  cell_of_.resize(n);
  cell_start_.assign(ncell_ + 2, 0);
  for (std::size_t i = 0; i < n; ++i) {
    cell_of_[i] = static_cast<std::uint32_t>(large_[i] ? ncell_ : cell_index(p, i));
    ++cell_start_[cell_of_[i] + 1];
  }
  for (std::size_t c = 0; c < ncell_ + 1; ++c) cell_start_[c + 1] += cell_start_[c];
  for (std::size_t i = 0; i < n; ++i) perm[cell_start_[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
  return perm;
}

template <class T>
void NeighbourSearch<T>::half_list(const Particles<2, T>& p, T skin, std::vector<std::uint32_t>& start,
                                   std::vector<std::uint32_t>& partner, std::size_t expected_pairs) {
  const std::size_t n = p.size();
  // bin small particles
  cell_of_.resize(n);
  cell_start_.assign(ncell_ + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    cell_of_[i] = static_cast<std::uint32_t>(cell_index(p, i));
    if (!large_[i]) ++cell_start_[cell_of_[i] + 1];
  }
  for (std::size_t c = 0; c < ncell_; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_list_.resize(cell_start_[ncell_]);
  {
    std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
      if (!large_[i]) cell_list_[fill[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
  }

  start.assign(n + 1, 0);
  partner.clear();
  partner.reserve(expected_pairs + n);
  const auto& X = p.x[0];
  const auto& Y = p.x[1];
  const auto& Rad = p.radius;
  auto within = [&](std::size_t i, std::size_t j) {
    const T dx = X[i] - X[j], dy = Y[i] - Y[j], rc = Rad[i] + Rad[j] + skin;
    return dx * dx + dy * dy < rc * rc;
  };
  const long ncx = static_cast<long>(nc_[0]), ncy = static_cast<long>(nc_[1]);
  auto scan_cell = [&](std::size_t i, long ux, long uy) {
    if (ux < 0 || uy < 0 || ux >= ncx || uy >= ncy) return;
    const std::size_t c = static_cast<std::size_t>(ux) + nc_[0] * static_cast<std::size_t>(uy);
    for (std::uint32_t q = cell_start_[c]; q < cell_start_[c + 1]; ++q) {
      const std::uint32_t j = cell_list_[q];
      if (within(i, j)) partner.push_back(j);
    }
  };
  for (std::size_t i = 0; i < n; ++i) {
    start[i] = static_cast<std::uint32_t>(partner.size());
    const long cx = static_cast<long>(cell_coord(p, i, 0)), cy = static_cast<long>(cell_coord(p, i, 1));
    if (!large_[i]) {
      // half stencil: own cell (j > i) and the forward cells E, NW, N, NE
      const std::size_t own = static_cast<std::size_t>(cx) + nc_[0] * static_cast<std::size_t>(cy);
      for (std::uint32_t q = cell_start_[own]; q < cell_start_[own + 1]; ++q) {
        const std::uint32_t j = cell_list_[q];
        if (j > i && within(i, j)) partner.push_back(j);
      }
      const long offs[4][2] = {{1, 0}, {-1, 1}, {0, 1}, {1, 1}};
      for (const auto& o : offs) scan_cell(i, cx + o[0], cy + o[1]);
    } else {
      // a large particle scans every cell its cutoff can reach, and other large ones (j > i)
      const long reach = static_cast<long>(std::ceil((Rad[i] + r_small_max_ + skin) / h_));
      for (long uy = cy - reach; uy <= cy + reach; ++uy)
        for (long ux = cx - reach; ux <= cx + reach; ++ux) scan_cell(i, ux, uy);
      for (std::size_t j = i + 1; j < n; ++j)
        if (large_[j] && within(i, j)) partner.push_back(static_cast<std::uint32_t>(j));
    }
  }
  start[n] = static_cast<std::uint32_t>(partner.size());
}

template class NeighbourSearch<double>;
template class NeighbourSearch<float>;

}  // namespace qs
