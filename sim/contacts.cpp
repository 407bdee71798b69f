#include "sim/contacts.h"

namespace qs {

template <int D, class T>
void ContactList<D, T>::init(std::size_t n, std::size_t nwalls, bool rolling) {
  nwalls_ = nwalls;
  rolling_ = rolling;
  start_.assign(n + 1, 0);
  partner_.clear();
  pair_.assign(0, rolling);
  near_wall_.clear();
  wall_.assign(n * nwalls, rolling);
  builds_ = 0;
  build_reverse_index();
}

template <int D, class T>
void ContactList<D, T>::replace_pairs(std::vector<std::uint32_t> start, std::vector<std::uint32_t> partner,
                                      const std::vector<std::uint32_t>& old_of_new) {
  const std::size_t n = start.size() - 1;
  ContactHistory<T> h;
  h.assign(partner.size(), rolling_);
  auto find_old = [&](std::uint32_t oa, std::uint32_t ob) -> std::int64_t {
    for (std::uint32_t k = start_[oa]; k < start_[oa + 1]; ++k)
      if (partner_[k] == ob) return k;
    return -1;
  };
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t k = start[i]; k < start[i + 1]; ++k) {
      const std::uint32_t oi = old_of_new[i], oj = old_of_new[partner[k]];
      if (const std::int64_t ko = find_old(oi, oj); ko >= 0) {
        h.tangential[k] = pair_.tangential[ko];
        if (rolling_) h.rolling[k] = pair_.rolling[ko];
      } else if (const std::int64_t kr = find_old(oj, oi); kr >= 0) {
        // stored the other way round: tangential history is the same, rolling flips
        h.tangential[k] = pair_.tangential[kr];
        if (rolling_) h.rolling[k] = -pair_.rolling[kr];
      }
    }
  start_ = std::move(start);
  partner_ = std::move(partner);
  pair_ = std::move(h);
  build_reverse_index();
}

template <int D, class T>
void ContactList<D, T>::permute_walls(const std::vector<std::uint32_t>& old_of_new) {
  auto apply = [&](std::vector<T>& vec) {
    if (vec.empty()) return;
    const std::vector<T> tmp = vec;
    for (std::size_t i = 0; i < old_of_new.size(); ++i)
      for (std::size_t k = 0; k < nwalls_; ++k) vec[i * nwalls_ + k] = tmp[old_of_new[i] * nwalls_ + k];
  };
  apply(wall_.tangential);
  apply(wall_.rolling);
}

template <int D, class T>
void ContactList<D, T>::build_reverse_index() {
  const std::size_t n = start_.size() - 1;
  rev_start_.assign(n + 1, 0);
  for (const std::uint32_t j : partner_) ++rev_start_[j + 1];
  for (std::size_t i = 0; i < n; ++i) rev_start_[i + 1] += rev_start_[i];
  rev_entry_.resize(partner_.size());
  rev_row_.resize(partner_.size());
  std::vector<std::uint32_t> fill(rev_start_.begin(), rev_start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t k = start_[i]; k < start_[i + 1]; ++k) {
      const std::uint32_t q = fill[partner_[k]]++;
      rev_entry_[q] = k;
      rev_row_[q] = static_cast<std::uint32_t>(i);
    }
}

template <int D, class T>
std::vector<PairHistory<T>> ContactList<D, T>::pair_histories(const std::vector<std::uint32_t>& id) const {
  std::vector<PairHistory<T>> out;
  for (std::size_t i = 0; i + 1 < start_.size(); ++i)
    for (std::uint32_t k = start_[i]; k < start_[i + 1]; ++k) {
      const T xi = pair_.tangential[k], xi_r = rolling_ ? pair_.rolling[k] : T(0);
      if (xi == 0 && xi_r == 0) continue;
      const std::uint32_t a = id[i], b = id[partner_[k]];
      out.push_back(a < b ? PairHistory<T>{a, b, xi, xi_r} : PairHistory<T>{b, a, xi, -xi_r});
    }
  std::sort(out.begin(), out.end(), [](const PairHistory<T>& x, const PairHistory<T>& y) {
    return std::tie(x.id_a, x.id_b) < std::tie(y.id_a, y.id_b);
  });
  return out;
}

template <int D, class T>
void ContactList<D, T>::set_pair_histories(const std::vector<PairHistory<T>>& h, const std::vector<std::uint32_t>& id) {
  const std::size_t n = id.size();
  std::vector<std::uint32_t> slot(n);
  for (std::size_t i = 0; i < n; ++i) slot[id[i]] = static_cast<std::uint32_t>(i);
  for (const PairHistory<T>& e : h) {
    if (e.id_a >= n || e.id_b >= n) throw ParameterError("pair history names an unknown particle");
    const std::uint32_t a = slot[e.id_a], b = slot[e.id_b];
    for (std::uint32_t k = start_[a]; k < start_[a + 1]; ++k)
      if (partner_[k] == b) {
        pair_.tangential[k] = e.xi;
        if (rolling_) pair_.rolling[k] = e.xi_r;  // stored oriented from id_a to id_b
      }
    for (std::uint32_t k = start_[b]; k < start_[b + 1]; ++k)
      if (partner_[k] == a) {
        pair_.tangential[k] = e.xi;
        if (rolling_) pair_.rolling[k] = -e.xi_r;
      }
  }
}

template <int D, class T>
std::vector<WallHistory<T>> ContactList<D, T>::wall_histories(const std::vector<std::uint32_t>& id) const {
  std::vector<WallHistory<T>> out;
  for (std::size_t i = 0; i < id.size(); ++i)
    for (std::size_t k = 0; k < nwalls_; ++k) {
      const T xi = wall_.tangential[i * nwalls_ + k], xi_r = rolling_ ? wall_.rolling[i * nwalls_ + k] : T(0);
      if (xi != 0 || xi_r != 0) out.push_back({id[i], static_cast<std::uint32_t>(k), xi, xi_r});
    }
  std::sort(out.begin(), out.end(), [](const WallHistory<T>& a, const WallHistory<T>& b) {
    return std::tie(a.id, a.wall) < std::tie(b.id, b.wall);
  });
  return out;
}

template <int D, class T>
void ContactList<D, T>::set_wall_histories(const std::vector<WallHistory<T>>& h, const std::vector<std::uint32_t>& id) {
  const std::size_t n = id.size();
  std::vector<std::uint32_t> slot(n);
  for (std::size_t i = 0; i < n; ++i) slot[id[i]] = static_cast<std::uint32_t>(i);
  for (const WallHistory<T>& e : h) {
    if (e.id >= n || e.wall >= nwalls_) throw ParameterError("wall history names an unknown particle or wall");
    wall_.tangential[slot[e.id] * nwalls_ + e.wall] = e.xi;
    if (rolling_) wall_.rolling[slot[e.id] * nwalls_ + e.wall] = e.xi_r;
  }
}

template <int D, class T>
void ContactList<D, T>::after_load(std::size_t n) {
  auto bad = [](const std::string& what) {
    throw ParameterError("saved contact list does not fit this scene: " + what);
  };
  if (start_.size() != n + 1 || start_.front() != 0) bad("pair_list.start has the wrong length");
  for (std::size_t i = 0; i < n; ++i)
    if (start_[i + 1] < start_[i]) bad("pair_list.start is not increasing");
  if (start_.back() != partner_.size()) bad("pair_list.start does not end at the number of pairs");
  for (const std::uint32_t j : partner_)
    if (j >= n) bad("pair_list.partner names a slot out of range");
  if (pair_.tangential.size() != partner_.size()) bad("pair_history.tangential has the wrong length");
  if (pair_.rolling.size() != (rolling_ ? partner_.size() : 0)) bad("pair_history.rolling has the wrong length");
  if (wall_.tangential.size() != n * nwalls_) bad("wall_history.tangential has the wrong length (wall count differs)");
  if (wall_.rolling.size() != (rolling_ ? n * nwalls_ : 0)) bad("wall_history.rolling has the wrong length");
  for (const std::uint32_t w : near_wall_)
    if (w >= n * nwalls_) bad("near_wall names a slot or wall out of range");
  build_reverse_index();
}

template class ContactList<2, double>;
template class ContactList<2, float>;

}  // namespace qs
