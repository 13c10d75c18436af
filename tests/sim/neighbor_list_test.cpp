// The cell-list Verlet list against brute force, and contact history across
// rebuilds and reorderings (sim/neighbor_list.h, sim/contact_history.h).
#include "sim/neighbor_list.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <utility>

#include "sim/contact_history.h"

namespace powderflow::sim {
namespace {

using PairSet = std::set<std::pair<std::int64_t, std::int64_t>>;

// A random 10:1 mixture: bulk radii 0.425..0.575, lubricant 0.05, a few fixed
// bed spheres; positions uniform in the box (overlaps allowed: only geometry).
Particles random_mixture(std::size_t n_big, std::size_t n_small, std::size_t n_fixed, const io::Box& box,
                         std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Particles p;
  const std::size_t n = n_big + n_small + n_fixed;
  p.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    p.id[i] = static_cast<std::int64_t>(1000 + 7 * i);  // ids differ from indices
    p.radius[i] = i < n_big ? 0.5 * (1.0 + 0.15 * (2.0 * u(rng) - 1.0)) : (i < n_big + n_small ? 0.05 : 0.5);
    p.species[i] = i < n_big ? io::kBulk : (i < n_big + n_small ? io::kLubricant : io::kBed);
    p.inv_mass[i] = i < n_big + n_small ? 1.0 : 0.0;
    p.x[i] = box.lo[0] + u(rng) * box.length(0);
    p.y[i] = box.lo[1] + u(rng) * box.length(1);
    p.z[i] = box.lo[2] + u(rng) * box.length(2);
  }
  return p;
}

PairSet brute_force(const Particles& p, const io::Box& box, double skin) {
  PairSet pairs;
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      if (p.fixed(i) && p.fixed(j)) continue;
      double d2 = 0.0;
      const double di[3] = {p.x[i] - p.x[j], p.y[i] - p.y[j], p.z[i] - p.z[j]};
      for (int a = 0; a < 3; ++a) {
        double d = di[a];
        if (box.periodic[a]) d -= box.length(a) * std::round(d / box.length(a));
        d2 += d * d;
      }
      const double cut = p.radius[i] + p.radius[j] + skin;
      if (d2 < cut * cut) pairs.emplace(i, j);
    }
  }
  return pairs;
}

PairSet listed(const NeighborList& list) {
  PairSet pairs;
  for (std::size_t q = 0; q < list.num_pairs(); ++q) pairs.emplace(list.first[q], list.second[q]);
  return pairs;
}

TEST(NeighborList, FindsExactlyTheBruteForcePairsOfAPolydisperseMixture) {
  for (bool z_periodic : {false, true}) {
    io::Box box;
    box.lo = {0.0, 0.0, 0.0};
    box.hi = {5.0, 4.0, 3.0};
    box.periodic = {true, true, z_periodic};
    const Particles p = random_mixture(60, 3000, 20, box, 7);
    const double skin = 0.02;
    const NeighborList list = build_neighbor_list(p, box, skin);
    const PairSet expected = brute_force(p, box, skin);
    EXPECT_GT(expected.size(), 1000u);
    EXPECT_EQ(list.num_pairs(), expected.size()) << "no duplicates";
    EXPECT_EQ(listed(list), expected);
    // CSR: first[] matches offsets, partners ascend, i < j.
    for (std::size_t i = 0; i + 1 < list.offsets.size(); ++i) {
      for (auto q = list.offsets[i]; q < list.offsets[i + 1]; ++q) {
        EXPECT_EQ(list.first[q], i);
        EXPECT_LT(list.first[q], list.second[q]);
        if (q > list.offsets[i]) {
          EXPECT_LT(list.second[q - 1], list.second[q]);
        }
      }
    }
    // Incidence: every pair appears once at each end.
    std::vector<int> seen(list.num_pairs(), 0);
    for (std::size_t k = 0; k < p.size(); ++k) {
      for (auto e = list.incident_offsets[k]; e < list.incident_offsets[k + 1]; ++e) {
        const auto code = list.incident[e], q = code >> 1;
        EXPECT_EQ((code & 1u) ? list.second[q] : list.first[q], k);
        ++seen[q];
      }
    }
    EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](int s) { return s == 2; }));
  }
}

TEST(NeighborList, RejectsABoxTooSmallForTheMinimumImage) {
  io::Box box;
  box.hi = {2.0, 5.0, 5.0};
  const Particles p = random_mixture(5, 0, 0, box, 1);
  EXPECT_THROW(build_neighbor_list(p, box, 0.1), std::runtime_error);
}

TEST(RebuildTrigger, FiresWhenAParticleMovesMoreThanHalfTheSkin) {
  io::Box box;
  box.hi = {5.0, 5.0, 5.0};
  Particles p = random_mixture(10, 0, 0, box, 3);
  RebuildTrigger trigger;
  trigger.reset(p);
  p.x[3] += 0.049;
  EXPECT_FALSE(trigger.due(p, box, 0.1));
  p.x[3] += 0.002;
  EXPECT_TRUE(trigger.due(p, box, 0.1));
  // Crossing the periodic boundary is a small displacement, not a jump of L.
  trigger.reset(p);
  p.y[4] = 4.99;
  Particles q = p;
  q.y[4] = 0.01;
  trigger.reset(p);
  EXPECT_FALSE(trigger.due(q, box, 0.1));
}

TEST(ContactHistory, SurvivesARebuildAndAReorder) {
  io::Box box;
  box.hi = {5.0, 5.0, 4.0};
  box.periodic = {true, true, false};
  Particles p = random_mixture(40, 800, 0, box, 11);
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
