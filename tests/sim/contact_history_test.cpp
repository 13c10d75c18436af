// Contact history across rebuilds and reorderings (sim/contact_history.h).
#include "sim/contact_history.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <numeric>

#include "tests/sim/random_mixture.h"

namespace powderflow::sim {
namespace {

using test::random_mixture;

// Dense ids (the engine's frames: an array maps them to storage) or sparse
// ones (the lookup then takes its hash-map path); either way not the indices.
void expect_history_survives_a_rebuild_and_a_reorder(bool dense_ids) {
  io::Box box;
  box.hi = {5.0, 5.0, 4.0};
  box.periodic = {true, true, false};
  Particles p = random_mixture(40, 800, 0, box, 11);
  for (std::size_t k = 0; k < p.size(); ++k) {
    p.id[k] = dense_ids ? static_cast<std::int64_t>(p.size() - k) + 2 : p.id[k] * 100000;
  }
  const NeighborList list = build_neighbor_list(p, box, 0.05);
  // A distinct spring per pair, seen from first[q].
  PairShear shear;
  shear.assign_zero(list.num_pairs());
  for (std::size_t q = 0; q < list.num_pairs(); ++q) {
    if (q % 3 == 0) continue;  // some pairs without history
    shear.sx[q] = 1e-3 * p.id[list.first[q]] + 1e-7 * p.id[list.second[q]];
    shear.sy[q] = -0.5 * shear.sx[q];
    shear.sz[q] = 0.25;
  }
  const io::ContactHistory history = collect_history(list, p.id, shear);
  for (std::size_t k = 0; k < history.size(); ++k) EXPECT_LT(history.id_i[k], history.id_j[k]);

  // Reverse the particle order: index order now disagrees with id order.
  Particles r = p;
  std::vector<std::size_t> perm(p.size());
  std::iota(perm.rbegin(), perm.rend(), std::size_t{0});
  for (std::size_t k = 0; k < p.size(); ++k) {
    r.id[k] = p.id[perm[k]];
    r.radius[k] = p.radius[perm[k]];
    r.inv_mass[k] = p.inv_mass[perm[k]];
    r.species[k] = p.species[perm[k]];
    r.x[k] = p.x[perm[k]];
    r.y[k] = p.y[perm[k]];
    r.z[k] = p.z[perm[k]];
  }
  const NeighborList list2 = build_neighbor_list(r, box, 0.05);
  ASSERT_EQ(list2.num_pairs(), list.num_pairs());
  const PairShear shear2 = distribute_history(history, list2, r.id);
  // Look every old pair up in the new list: same spring, sign by orientation.
  std::map<std::pair<std::int64_t, std::int64_t>, std::size_t> where;
  for (std::size_t q = 0; q < list2.num_pairs(); ++q)
    where[{r.id[list2.first[q]], r.id[list2.second[q]]}] = q;
  for (std::size_t q = 0; q < list.num_pairs(); ++q) {
    const std::int64_t a = p.id[list.first[q]], b = p.id[list.second[q]];
    double sign = 1.0;
    auto it = where.find({a, b});
    if (it == where.end()) {
      it = where.find({b, a});
      sign = -1.0;
    }
    ASSERT_NE(it, where.end());
    EXPECT_EQ(shear2.sx[it->second], sign * shear.sx[q]);
    EXPECT_EQ(shear2.sy[it->second], sign * shear.sy[q]);
    EXPECT_EQ(shear2.sz[it->second], sign * shear.sz[q]);
  }

  // A rebuild after motion keeps the springs of the pairs that remain.
  Particles moved = p;
  for (std::size_t k = 0; k < moved.size(); k += 2) moved.z[k] = std::min(moved.z[k] + 0.02, 3.99);
  const NeighborList list3 = build_neighbor_list(moved, box, 0.05);
  const PairShear shear3 = distribute_history(history, list3, moved.id);
  const io::ContactHistory again = collect_history(list3, moved.id, shear3);
  std::map<std::pair<std::int64_t, std::int64_t>, std::size_t> original;
  for (std::size_t k = 0; k < history.size(); ++k) original[{history.id_i[k], history.id_j[k]}] = k;
  for (std::size_t k = 0; k < again.size(); ++k) {
    const auto it = original.find({again.id_i[k], again.id_j[k]});
    ASSERT_NE(it, original.end()) << "a spring appeared from nowhere";
    EXPECT_EQ(again.sx[k], history.sx[it->second]);
    EXPECT_EQ(again.sy[k], history.sy[it->second]);
    EXPECT_EQ(again.sz[k], history.sz[it->second]);
  }
  EXPECT_GT(again.size(), history.size() / 2) << "most pairs are still candidates after 0.02 d_p";
  EXPECT_LE(again.size(), history.size());
}

TEST(ContactHistory, SurvivesARebuildAndAReorder) { expect_history_survives_a_rebuild_and_a_reorder(true); }

TEST(ContactHistory, SurvivesARebuildAndAReorderWithSparseIds) {
  expect_history_survives_a_rebuild_and_a_reorder(false);
}

TEST(ContactHistory, WallSpringsRoundTrip) {
  const std::vector<std::int64_t> ids = {5, 9, 2};
  PairShear wall;
  wall.assign_zero(3);
  wall.sx[1] = 0.5;
  wall.sz[2] = -1e-9;
  io::ContactHistory h;
  collect_wall_history(kBackingWallId, ids, wall, h);
  ASSERT_EQ(h.size(), 2u);
  const std::vector<std::int64_t> reordered = {2, 5, 9};
  const PairShear back = distribute_wall_history(kBackingWallId, h, reordered);
  EXPECT_EQ(back.sx[2], 0.5);
  EXPECT_EQ(back.sz[0], -1e-9);
  EXPECT_EQ(back.sx[1], 0.0);
}

}  // namespace
}  // namespace powderflow::sim
