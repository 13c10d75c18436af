#include "sim/contact_history.h"

#include <algorithm>
#include <numeric>
#include <unordered_map>

#include "sim/permutation.h"

namespace powderflow::sim {
namespace {

// Storage index of a particle id. Ids are dense in every frame powderflow
// writes or reads (0..N-1, LIGGGHTS 1..N): an array then, a hash map otherwise.
class IdIndex {
 public:
  explicit IdIndex(const std::vector<std::int64_t>& ids) {
    if (ids.empty()) return;
    const auto [lo, hi] = std::minmax_element(ids.begin(), ids.end());
    lo_ = *lo;
    const auto span = static_cast<std::uint64_t>(*hi - *lo);
    if (span < 4 * static_cast<std::uint64_t>(ids.size()) + 64) {
      dense_.assign(span + 1, -1);
      for (std::size_t i = 0; i < ids.size(); ++i)
        dense_[static_cast<std::size_t>(ids[i] - lo_)] = static_cast<std::int64_t>(i);
    } else {
      sparse_.reserve(ids.size());
      for (std::size_t i = 0; i < ids.size(); ++i) sparse_[ids[i]] = static_cast<std::int64_t>(i);
    }
  }
  // -1 for an id not present.
  std::int64_t find(std::int64_t id) const {
    if (!dense_.empty()) {
      if (id < lo_ || static_cast<std::uint64_t>(id - lo_) >= dense_.size()) return -1;
      return dense_[static_cast<std::size_t>(id - lo_)];
    }
    const auto it = sparse_.find(id);
    return it == sparse_.end() ? -1 : it->second;
  }

 private:
  std::int64_t lo_ = 0;
  std::vector<std::int64_t> dense_;
  std::unordered_map<std::int64_t, std::int64_t> sparse_;
};

void push(io::ContactHistory& h, std::int64_t a, std::int64_t b, double sx, double sy, double sz) {
  h.id_i.push_back(a);
  h.id_j.push_back(b);
  h.sx.push_back(sx);
  h.sy.push_back(sy);
  h.sz.push_back(sz);
}

}  // namespace

io::ContactHistory collect_history(const NeighborList& list, const std::vector<std::int64_t>& ids,
                                   const PairShear& shear) {
  io::ContactHistory h;
  for (std::size_t q = 0; q < list.num_pairs(); ++q) {
    if (shear.sx[q] == 0.0 && shear.sy[q] == 0.0 && shear.sz[q] == 0.0) continue;
    const std::int64_t a = ids[list.first[q]], b = ids[list.second[q]];
    if (a < b) {
      push(h, a, b, shear.sx[q], shear.sy[q], shear.sz[q]);
    } else {
      push(h, b, a, -shear.sx[q], -shear.sy[q], -shear.sz[q]);
    }
  }
  return h;
}

PairShear distribute_history(const io::ContactHistory& history, const NeighborList& list,
                             const std::vector<std::int64_t>& ids) {
  PairShear shear;
  shear.assign_zero(list.num_pairs());
  if (history.size() == 0) return shear;
  const IdIndex index(ids);
  const std::size_t n = ids.size();
  // The entries by particle, each under both its ends (CSR by storage index).
  std::vector<std::uint32_t> start(n + 1, 0);
  std::vector<std::int64_t> end_i(history.size()), end_j(history.size());
  for (std::size_t k = 0; k < history.size(); ++k) {
    end_i[k] = index.find(history.id_i[k]);
    end_j[k] = index.find(history.id_j[k]);
    if (end_i[k] < 0 || end_j[k] < 0) continue;  // a wall's entry, or a particle not in the list
    ++start[static_cast<std::size_t>(end_i[k]) + 1];
    ++start[static_cast<std::size_t>(end_j[k]) + 1];
  }
  for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i];
  std::vector<std::uint32_t> entries(start[n]), fill(start.begin(), start.end() - 1);
  for (std::size_t k = 0; k < history.size(); ++k) {
    if (end_i[k] < 0 || end_j[k] < 0) continue;
    entries[fill[static_cast<std::size_t>(end_i[k])]++] = static_cast<std::uint32_t>(k);
    entries[fill[static_cast<std::size_t>(end_j[k])]++] = static_cast<std::uint32_t>(k);
  }
  // Per owner of the list: mark its partners' pair slots, then match the
  // owner's entries against the marks. Later entries for the same pair win.
  constexpr std::uint32_t kUnlisted = ~0u;
  std::vector<std::uint32_t> slot_of(n, kUnlisted);
  for (std::size_t f = 0; f < n; ++f) {
    if (list.offsets[f] == list.offsets[f + 1] || start[f] == start[f + 1]) continue;
    for (auto q = list.offsets[f]; q < list.offsets[f + 1]; ++q) slot_of[list.second[q]] = q;
    for (auto e = start[f]; e < start[f + 1]; ++e) {
      const std::uint32_t k = entries[e];
      const bool f_is_i = static_cast<std::size_t>(end_i[k]) == f;
      const auto partner = static_cast<std::size_t>(f_is_i ? end_j[k] : end_i[k]);
      const std::uint32_t q = slot_of[partner];
      if (q == kUnlisted) continue;  // not listed under f (under its partner, or no longer in contact)
      const double sign = f_is_i ? 1.0 : -1.0;  // the entry's spring is seen from id_i
      shear.sx[q] = sign * history.sx[k];
      shear.sy[q] = sign * history.sy[k];
      shear.sz[q] = sign * history.sz[k];
    }
    for (auto q = list.offsets[f]; q < list.offsets[f + 1]; ++q) slot_of[list.second[q]] = kUnlisted;
  }
  return shear;
}

void collect_wall_history(std::int64_t wall_id, const std::vector<std::int64_t>& ids, const PairShear& shear,
                          io::ContactHistory& out) {
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (shear.sx[i] == 0.0 && shear.sy[i] == 0.0 && shear.sz[i] == 0.0) continue;
    push(out, wall_id, ids[i], shear.sx[i], shear.sy[i], shear.sz[i]);
  }
}

PairShear distribute_wall_history(std::int64_t wall_id, const io::ContactHistory& history,
                                  const std::vector<std::int64_t>& ids) {
  const IdIndex index(ids);
  PairShear shear;
  shear.assign_zero(ids.size());
  for (std::size_t k = 0; k < history.size(); ++k) {
    if (history.id_i[k] != wall_id) continue;
    const std::int64_t i = index.find(history.id_j[k]);
    if (i < 0) continue;
    shear.sx[i] = history.sx[k];
    shear.sy[i] = history.sy[k];
    shear.sz[i] = history.sz[k];
  }
  return shear;
}

void sort_by_ids(io::ContactHistory& history) {
  std::vector<std::size_t> order(history.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&history](std::size_t a, std::size_t b) {
    return std::pair(history.id_i[a], history.id_j[a]) < std::pair(history.id_i[b], history.id_j[b]);
  });
  apply_order(history.id_i, order);
  apply_order(history.id_j, order);
  for (auto* v : {&history.sx, &history.sy, &history.sz}) apply_order(*v, order);
}

}  // namespace powderflow::sim
