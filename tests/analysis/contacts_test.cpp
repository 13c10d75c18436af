#include "analysis/contacts/contacts.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>
#include <utility>

#include "tests/analysis/analysis_test_frames.h"

namespace powderflow::analysis {
namespace {

using testing::add_particle;
using testing::cubic_lattice;
using testing::empty_frame;

std::int64_t total(const SpeciesPairCounts& c) {
  std::int64_t t = 0;
  for (std::size_t a = 0; a < c.size(); ++a)
    for (std::size_t b = a; b < c.size(); ++b) t += c[a][b];
  return t;
}

TEST(Contacts, PeriodicSimpleCubicHasThreeContactsPerParticle) {
  // 4^3 spheres, pitch 1, radius 0.5005: each overlaps its 6 face neighbours
  // by 1e-3, through the periodic images too; diagonal neighbours are far.
  const auto f = cubic_lattice(4, 4, 1.0, 0.5005, true);
  const auto c = compute_contacts(f, {});
  EXPECT_EQ(c.n(io::kBulk, io::kBulk), 3 * 64);
  for (const auto& z : c.coordination) EXPECT_EQ(z[io::kBulk], 6);
  for (const auto& counts : c.count_within) EXPECT_EQ(total(counts), 3 * 64);
}

TEST(Contacts, OpenAxisCountsNoImageContacts) {
  // 4 x 4 periodic, 3 layers open in z: 2 * 48 in-layer + 2 * 16 between layers.
  const auto f = cubic_lattice(4, 3, 1.0, 0.5005, false);
  const auto c = compute_contacts(f, {});
  EXPECT_EQ(c.n(io::kBulk, io::kBulk), 2 * 48 + 2 * 16);
}

TEST(Contacts, GapToleranceCountsNearContacts) {
  // Radius 0.4999: gaps of 2e-4 = 4.0e-4 r; overlap count 0, n(1e-4) = 0,
  // n(1e-3) = n(1e-2) = all 192 face pairs.
  const auto f = cubic_lattice(4, 4, 1.0, 0.4999, true);
  const auto c = compute_contacts(f, {});
  ASSERT_EQ(c.count_within.size(), 4u);
  EXPECT_EQ(total(c.count), 0);
  EXPECT_EQ(total(c.count_within[0]), 0);
  EXPECT_EQ(total(c.count_within[1]), 0);
  EXPECT_EQ(total(c.count_within[2]), 192);
  EXPECT_EQ(total(c.count_within[3]), 192);
  EXPECT_EQ(c.pairs.size(), 192u);
  for (const double g : c.pairs.gap) EXPECT_NEAR(g, 2e-4, 1e-12);
}

TEST(Contacts, ClusterCountsByPairTypeAcrossTheBoundary) {
  auto f = empty_frame(5, 5, 10);
  const double R = 0.5, r = 0.05;
  const auto bulk = add_particle(f, io::kBulk, R, 0.2, 2.5, 3.0);
  // Three lubricants overlapping the bulk sphere; one of them is across the x boundary.
  add_particle(f, io::kLubricant, r, 0.2, 2.5, 3.0 + R + r - 1e-3);
  add_particle(f, io::kLubricant, r, 0.2, 2.5 + R + r - 1e-3, 3.0);
  const auto across = add_particle(f, io::kLubricant, r, 5.0 + 0.2 - (R + r - 1e-3), 2.5, 3.0);
  // A lubricant pair touching each other only, far away.
  add_particle(f, io::kLubricant, r, 2.5, 2.5, 8.0);
  add_particle(f, io::kLubricant, r, 2.5, 2.5, 8.0 + 2 * r - 1e-4);
  // A bed sphere under the bulk one, and a lubricant on the bed.
  const auto bed = add_particle(f, io::kBed, R, 0.2, 2.5, 3.0 - 2 * R + 1e-3);
  add_particle(f, io::kLubricant, r, 0.2 + R + r - 1e-3, 2.5, 3.0 - 2 * R + 1e-3);
  const auto c = compute_contacts(f, {});
  EXPECT_EQ(c.n(io::kBulk, io::kBulk), 0);
  EXPECT_EQ(c.n(io::kBulk, io::kLubricant), 3);
  EXPECT_EQ(c.n(io::kLubricant, io::kBulk), 3);
  EXPECT_EQ(c.n(io::kLubricant, io::kLubricant), 1);
  EXPECT_EQ(c.n(io::kBulk, io::kBed), 1);
  EXPECT_EQ(c.n(io::kLubricant, io::kBed), 1);
  EXPECT_EQ(c.coordination[bulk][io::kLubricant], 3);
  EXPECT_EQ(c.coordination[bulk][io::kBed], 1);
  EXPECT_EQ(c.coordination[across][io::kBulk], 1);
  EXPECT_EQ(c.coordination[bed][io::kLubricant], 1);
}

TEST(Contacts, MatchesBruteForceOnARandomBidisperseMixture) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  auto f = empty_frame(4, 3, 6);
  for (int k = 0; k < 60; ++k)
    add_particle(f, io::kBulk, 0.425 + 0.15 * u(rng), 4 * u(rng), 3 * u(rng), 6 * u(rng));
  for (int k = 0; k < 3000; ++k) add_particle(f, io::kLubricant, 0.05, 4 * u(rng), 3 * u(rng), 6 * u(rng));
  add_particle(f, io::kLubricant, 0.05, -0.01, 3.02, 7.5);  // outside the box: wrapped in x, y
  ContactParams params;
  params.gap_tolerances = {0.0, 0.5};
  const auto c = compute_contacts(f, params);

  const auto& p = f.particles;
  std::set<std::pair<int, int>> expected_overlap, expected_near;
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double dx = minimum_image(p.x[j] - p.x[i], 4, true);
      const double dy = minimum_image(p.y[j] - p.y[i], 3, true);
      const double dz = p.z[j] - p.z[i];
      const double gap = std::sqrt(dx * dx + dy * dy + dz * dz) - p.radius[i] - p.radius[j];
      if (gap < 0) expected_overlap.emplace(i, j);
      if (gap < 0.5 * std::min(p.radius[i], p.radius[j])) expected_near.emplace(i, j);
    }
  }
  std::set<std::pair<int, int>> found_overlap, found_near;
  for (std::size_t m = 0; m < c.pairs.size(); ++m) {
    ASSERT_LT(c.pairs.i[m], c.pairs.j[m]);
    found_near.emplace(c.pairs.i[m], c.pairs.j[m]);
    if (c.pairs.gap[m] < 0) found_overlap.emplace(c.pairs.i[m], c.pairs.j[m]);
  }
  EXPECT_GT(expected_overlap.size(), 100u);
  EXPECT_EQ(found_overlap, expected_overlap);
  EXPECT_EQ(found_near, expected_near);
  EXPECT_EQ(total(c.count), static_cast<std::int64_t>(expected_overlap.size()));
  EXPECT_EQ(total(c.count_within[1]), static_cast<std::int64_t>(expected_near.size()));
}

TEST(Contacts, RejectsABoxTooSmallForMinimumImage) {
  const auto f = cubic_lattice(2, 2, 1.0, 0.5005, true);
  EXPECT_THROW(compute_contacts(f, {}), std::invalid_argument);
}

}  // namespace
}  // namespace powderflow::analysis
