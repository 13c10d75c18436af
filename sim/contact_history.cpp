#include "sim/contact_history.h"

#include <algorithm>
#include <numeric>
#include <unordered_map>

#include "sim/permutation.h"

namespace powderflow::sim {
namespace {

struct IdPair {
  std::int64_t a, b;
  bool operator==(const IdPair&) const = default;
};
struct IdPairHash {
  std::size_t operator()(const IdPair& k) const {
    const auto h = static_cast<std::uint64_t>(k.a) * 0x9E3779B97F4A7C15ull ^
                   (static_cast<std::uint64_t>(k.b) + 0x632BE59BD9B4E019ull);
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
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
  std::unordered_map<IdPair, std::size_t, IdPairHash> where;
  where.reserve(history.size());
  for (std::size_t k = 0; k < history.size(); ++k) where[{history.id_i[k], history.id_j[k]}] = k;
  PairShear shear;
  shear.assign_zero(list.num_pairs());
  if (where.empty()) return shear;
  for (std::size_t q = 0; q < list.num_pairs(); ++q) {
    const std::int64_t a = ids[list.first[q]], b = ids[list.second[q]];
    const bool same_order = a < b;
    const auto it = where.find(same_order ? IdPair{a, b} : IdPair{b, a});
    if (it == where.end()) continue;
    const double sign = same_order ? 1.0 : -1.0;
    shear.sx[q] = sign * history.sx[it->second];
    shear.sy[q] = sign * history.sy[it->second];
    shear.sz[q] = sign * history.sz[it->second];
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
  std::unordered_map<std::int64_t, std::size_t> index;
  index.reserve(ids.size());
  for (std::size_t i = 0; i < ids.size(); ++i) index[ids[i]] = i;
  PairShear shear;
  shear.assign_zero(ids.size());
  for (std::size_t k = 0; k < history.size(); ++k) {
    if (history.id_i[k] != wall_id) continue;
    const auto it = index.find(history.id_j[k]);
    if (it == index.end()) continue;
    shear.sx[it->second] = history.sx[k];
    shear.sy[it->second] = history.sy[k];
    shear.sz[it->second] = history.sz[k];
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
