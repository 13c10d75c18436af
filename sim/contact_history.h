// Tangential contact history (one spring per pair) and its remapping across
// neighbour-list rebuilds and reorderings. The id-keyed io::ContactHistory is
// the one plain form: a rebuild goes list -> ContactHistory -> new list, and
// checkpoints store the same thing.
#pragma once

#include <cstdint>
#include <vector>

#include "io/frame.h"
#include "sim/neighbor_list.h"

namespace powderflow::sim {

// Per-pair spring of a NeighborList, seen from first[p] (n from second to first).
struct PairShear {
  std::vector<double> sx, sy, sz;
  void assign_zero(std::size_t n) {
    sx.assign(n, 0.0);
    sy.assign(n, 0.0);
    sz.assign(n, 0.0);
  }
};

// Wall contacts are stored with id_i = the wall's (negative) code and
// id_j = the particle id; their spring is seen from the particle.
inline constexpr std::int64_t kBackingWallId = -1;

// The non-zero springs of `list`, keyed by particle ids with id_i < id_j
// (the spring is negated when a pair's index order and id order differ).
io::ContactHistory collect_history(const NeighborList& list, const std::vector<std::int64_t>& ids,
                                   const PairShear& shear);

// Springs for the pairs of `list` from `history`; pairs not in it start at zero,
// entries for pairs not in the list are dropped (they are no longer in contact).
PairShear distribute_history(const io::ContactHistory& history, const NeighborList& list,
                             const std::vector<std::int64_t>& ids);

// Per-particle springs against one wall, to and from the same plain form.
void collect_wall_history(std::int64_t wall_id, const std::vector<std::int64_t>& ids, const PairShear& shear,
                          io::ContactHistory& out);
PairShear distribute_wall_history(std::int64_t wall_id, const io::ContactHistory& history,
                                  const std::vector<std::int64_t>& ids);

// Entries sorted by (id_i, id_j): the same content gives the same arrays
// whatever the storage order it was collected in (checkpoints).
void sort_by_ids(io::ContactHistory& history);

}  // namespace powderflow::sim
