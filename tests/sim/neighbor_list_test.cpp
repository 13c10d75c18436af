// The cell-list Verlet list against brute force (sim/neighbor_list.h).
#include "sim/neighbor_list.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <utility>

#include "tests/sim/random_mixture.h"

namespace powderflow::sim {
namespace {

using test::random_mixture;
using PairSet = std::set<std::pair<std::int64_t, std::int64_t>>;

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

// With storage order unlike rank order, pairs are oriented and incident
// lists sorted by rank: the orders every force sum follows.
TEST(NeighborList, OrientsPairsAndSortsIncidenceByRank) {
  io::Box box;
  box.lo = {0.0, 0.0, 0.0};
  box.hi = {5.0, 4.0, 3.0};
  box.periodic = {true, true, false};
  Particles p = random_mixture(60, 3000, 20, box, 9);
  std::mt19937 rng(5);
  std::shuffle(p.rank.begin(), p.rank.end(), rng);
  const NeighborList list = build_neighbor_list(p, box, 0.02);
  PairSet unordered;
  for (std::size_t q = 0; q < list.num_pairs(); ++q) {
    unordered.emplace(std::min(list.first[q], list.second[q]), std::max(list.first[q], list.second[q]));
  }
  EXPECT_EQ(unordered, brute_force(p, box, 0.02));
  for (std::size_t i = 0; i + 1 < list.offsets.size(); ++i) {
    for (auto q = list.offsets[i]; q < list.offsets[i + 1]; ++q) {
      EXPECT_LT(p.rank[list.first[q]], p.rank[list.second[q]]);
      if (q > list.offsets[i]) {
        EXPECT_LT(p.rank[list.second[q - 1]], p.rank[list.second[q]]);
      }
    }
  }
  for (std::size_t k = 0; k < p.size(); ++k) {
    std::uint32_t previous = 0;
    for (auto e = list.incident_offsets[k]; e < list.incident_offsets[k + 1]; ++e) {
      const auto code = list.incident[e], q = code >> 1;
      const auto partner = (code & 1u) ? list.first[q] : list.second[q];
      ASSERT_EQ((code & 1u) ? list.second[q] : list.first[q], k);
      if (e > list.incident_offsets[k]) {
        EXPECT_LT(previous, p.rank[partner]);
      }
      previous = p.rank[partner];
    }
  }
}

TEST(NeighborList, RejectsABoxTooSmallForTheMinimumImage) {
  io::Box box;
  box.hi = {2.0, 5.0, 5.0};
  const Particles p = random_mixture(5, 0, 0, box, 1);
  EXPECT_THROW(build_neighbor_list(p, box, 0.1), std::runtime_error);
}

// A pair can close by at most the sum of its two displacements: the list
// (skin 0.1) stays complete until two particles can together have moved 0.1.
TEST(RebuildTrigger, FiresOnceTwoParticlesCanHaveClosedTheSkin) {
  io::Box box;
  box.hi = {5.0, 5.0, 5.0};
  Particles p = random_mixture(10, 0, 0, box, 3);
  RebuildTrigger trigger;
  trigger.reset(p);
  Particles q = p;
  q.x[3] += 0.099;  // one mover, the rest at rest: every pair closes by < 0.1
  EXPECT_FALSE(trigger.due(q, box, 0.1));
  q.x[3] += 0.002;
  EXPECT_TRUE(trigger.due(q, box, 0.1));
  q = p;
  q.x[3] += 0.049;  // two movers towards each other: 0.098
  q.x[5] -= 0.049;
  EXPECT_FALSE(trigger.due(q, box, 0.1));
  q.x[3] += 0.002;
  q.x[5] -= 0.002;
  EXPECT_TRUE(trigger.due(q, box, 0.1));
  q = p;
  q.y[3] += 0.04;  // on different axes the diagonal counts: sqrt(0.08^2 + 0.08^2)
  q.z[3] += 0.04;
  q.y[5] -= 0.04;
  q.z[5] -= 0.04;
  EXPECT_TRUE(trigger.due(q, box, 0.1));
}

TEST(RebuildTrigger, ACommonShiftMovesNoPairAndCrossingTheBoundaryIsNoJump) {
  io::Box box;
  box.hi = {5.0, 5.0, 5.0};
  box.periodic = {true, true, false};
  Particles p = random_mixture(10, 0, 0, box, 3);
  RebuildTrigger trigger;
  trigger.reset(p);
  Particles q = p;
  for (std::size_t i = 0; i < q.size(); ++i) {
    q.x[i] += 0.3;  // three skins, every particle alike
    q.z[i] -= 0.3;
  }
  const DisplacementBox moved = trigger.displacements(q, box);
  EXPECT_NEAR(moved.lo[0], 0.3, 1e-12);
  EXPECT_NEAR(moved.hi[2], -0.3, 1e-12);
  EXPECT_FALSE(trigger.due(q, box, 0.1));
  q.x[7] += 0.11;
  EXPECT_TRUE(trigger.due(q, box, 0.1));
  // Crossing the periodic boundary is a small displacement, not a jump of L.
  p.y[4] = 4.99;
  trigger.reset(p);
  q = p;
  q.y[4] = 0.01;
  EXPECT_FALSE(trigger.due(q, box, 0.1));
  EXPECT_NEAR(trigger.displacements(q, box).hi[1], 0.02, 1e-12);
}

}  // namespace
}  // namespace powderflow::sim
