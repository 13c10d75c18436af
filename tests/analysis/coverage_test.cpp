#include "analysis/coverage/coverage.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "tests/analysis/analysis_test_frames.h"

namespace powderflow::analysis {
namespace {

constexpr double kPi = std::numbers::pi;

Cap cap_at(double polar, double azimuth, double angle) {
  return {{std::sin(polar) * std::cos(azimuth), std::sin(polar) * std::sin(azimuth), std::cos(polar)}, angle};
}
double single(double angle) { return 0.5 * (1 - std::cos(angle)); }

// Analytical area of the intersection of two caps (angular radii a1, a2,
// axes theta apart, crossing circles), by Gauss-Bonnet on the lens: two arcs
// of azimuth span 2 phi_i and two corners with exterior angle gamma.
double lens_area(double a1, double a2, double theta) {
  const double phi1 =
      std::acos((std::cos(a2) - std::cos(a1) * std::cos(theta)) / (std::sin(a1) * std::sin(theta)));
  const double phi2 =
      std::acos((std::cos(a1) - std::cos(a2) * std::cos(theta)) / (std::sin(a2) * std::sin(theta)));
  const double gamma =
      std::acos((std::cos(theta) - std::cos(a1) * std::cos(a2)) / (std::sin(a1) * std::sin(a2)));
  return 2 * kPi - 2 * phi1 * std::cos(a1) - 2 * phi2 * std::cos(a2) - 2 * gamma;
}

// The same area by direct quadrature in polar rings about cap 1 (Simpson).
double lens_area_quadrature(double a1, double a2, double theta) {
  const int n = 200000;
  const auto f = [&](double t) {
    if (t <= 0) return 0.0;
    const double c = (std::cos(a2) - std::cos(t) * std::cos(theta)) / (std::sin(t) * std::sin(theta));
    const double span = c <= -1 ? 2 * kPi : (c >= 1 ? 0.0 : 2 * std::acos(c));
    return std::sin(t) * span;
  };
  const double h = a1 / n;
  double s = f(0) + f(a1);
  for (int i = 1; i < n; ++i) s += (i % 2 ? 4 : 2) * f(i * h);
  return s * h / 3;
}

TEST(CapUnion, SingleCapIsOneMinusCosOverTwo) {
  for (const double a : {0.01, 0.0913, 0.5, 1.2, kPi / 2}) {
    const auto u = cap_union_exact({cap_at(0.3, 1.0, a)});
    ASSERT_FALSE(u.degenerate);
    EXPECT_NEAR(u.fraction, single(a), 1e-14);
  }
}

TEST(CapUnion, DisjointCapsAdd) {
  const auto u = cap_union_exact({cap_at(0.2, 0, 0.1), cap_at(2.0, 1, 0.3), cap_at(1.0, 3, 0.05)});
  ASSERT_FALSE(u.degenerate);
  EXPECT_NEAR(u.fraction, single(0.1) + single(0.3) + single(0.05), 1e-14);
}

TEST(CapUnion, OverlappingCapsSubtractTheLens) {
  for (const auto& [a1, a2, theta] :
       {std::array{0.3, 0.2, 0.4}, std::array{0.09, 0.09, 0.12}, std::array{1.0, 0.6, 1.2}}) {
    const double lens = lens_area(a1, a2, theta);
    EXPECT_NEAR(lens, lens_area_quadrature(a1, a2, theta), 1e-8);
    const auto u = cap_union_exact({cap_at(0.7, 0.2, a1), cap_at(0.7 + theta, 0.2, a2)});
    ASSERT_FALSE(u.degenerate);
    EXPECT_NEAR(u.fraction, single(a1) + single(a2) - lens / (4 * kPi), 1e-13);
  }
}

TEST(CapUnion, ContainedCapAddsNothing) {
  const auto u = cap_union_exact({cap_at(1, 1, 0.5), cap_at(1.1, 1, 0.2)});
  ASSERT_FALSE(u.degenerate);
  EXPECT_NEAR(u.fraction, single(0.5), 1e-14);
}

TEST(CapUnion, CoveringCapsGiveOne) {
  // Tetrahedron (covering radius 70.53 deg) with 80 deg caps; octahedron
  // (54.74 deg) with 60 deg caps.
  const double t = std::acos(-1.0 / 3);
  const auto tetra = cap_union_exact({cap_at(0, 0, 1.396), cap_at(t, 0, 1.396), cap_at(t, 2 * kPi / 3, 1.396),
                                      cap_at(t, 4 * kPi / 3, 1.396)});
  ASSERT_FALSE(tetra.degenerate);
  EXPECT_NEAR(tetra.fraction, 1.0, 1e-14);
  std::vector<Cap> octa;
  for (int k = 0; k < 4; ++k) octa.push_back(cap_at(kPi / 2, k * kPi / 2, kPi / 3));
  octa.push_back(cap_at(0, 0, kPi / 3));
  octa.push_back(cap_at(kPi, 0, kPi / 3));
  const auto u = cap_union_exact(octa);
  ASSERT_FALSE(u.degenerate);
  EXPECT_NEAR(u.fraction, 1.0, 1e-14);
}

TEST(CapUnion, RingAroundTheEquatorHasTwoBoundaryLoops) {
  // 12 caps of 20 deg on the equator, 30 deg apart: one component with two
  // boundary loops (chi = 0). Reference: the area element is dz dphi, and at
  // height z each cap covers |phi - phi_c| <= acos(cos(a) / sqrt(1 - z^2)).
  const double a = 20 * kPi / 180;
  std::vector<Cap> ring;
  for (int k = 0; k < 12; ++k) ring.push_back(cap_at(kPi / 2, k * kPi / 6, a));
  const auto u = cap_union_exact(ring);
  ASSERT_FALSE(u.degenerate);
  const int n = 400000;
  const double z_max = std::sin(a), h = 2 * z_max / n;
  double area = 0;
  for (int i = 0; i < n; ++i) {
    const double z = -z_max + (i + 0.5) * h, rho = std::sqrt(1 - z * z);
    if (rho <= std::cos(a)) continue;
    area += std::min(2 * kPi, 12 * 2 * std::acos(std::cos(a) / rho)) * h;
  }
  EXPECT_NEAR(u.fraction, area / (4 * kPi), 1e-9);
}

TEST(CapUnion, ExactAgreesWithDenseSamplingOnRandomCoatings) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g;
  for (const int n_caps : {50, 300, 600}) {
    std::vector<Cap> caps;
    for (int k = 0; k < n_caps; ++k) {
      double x = g(rng), y = g(rng), z = g(rng);
      const double n = std::sqrt(x * x + y * y + z * z);
      caps.push_back({{x / n, y / n, z / n}, std::asin(0.05 / (0.55 - 1e-3 * (k % 3)))});
    }
    const auto u = cap_union_exact(caps);
    ASSERT_FALSE(u.degenerate);
    EXPECT_NEAR(u.fraction, cap_union_sampled(caps, SpherePoints(1 << 18)), 1e-3) << n_caps << " caps";
  }
}

TEST(CapUnion, FlagsIdenticalCapsAsDegenerate) {
  EXPECT_TRUE(cap_union_exact({cap_at(1, 1, 0.2), cap_at(1, 1, 0.2)}).degenerate);
}

TEST(Coverage, FromSpheresWithFallbackAndFreeLubricant) {
  auto f = testing::empty_frame(5, 5, 10);
  const double R = 0.5, r = 0.05, D = R + r - 1e-4;
  const auto a = testing::add_particle(f, io::kBulk, R, 1.0, 1.0, 3.0);
  testing::add_particle(f, io::kLubricant, r, 1.0, 1.0, 3.0 + D);
  testing::add_particle(f, io::kLubricant, r, 1.0, 1.0, 3.0 - D);
  // Second bulk sphere: two lubricants at the same spot (degenerate -> sampled).
  const auto b = testing::add_particle(f, io::kBulk, R, 3.0, 3.0, 3.0);
  testing::add_particle(f, io::kLubricant, r, 3.0 + D, 3.0, 3.0);
  testing::add_particle(f, io::kLubricant, r, 3.0 + D, 3.0, 3.0);
  // Free lubricant, and a bed sphere that is not counted as bulk.
  testing::add_particle(f, io::kLubricant, r, 2.0, 4.0, 8.0);
  testing::add_particle(f, io::kBed, R, 4.5, 1.0, 0.5);
  const auto contacts = compute_contacts(f, {});
  const auto c = compute_coverage(f, contacts, {});
  ASSERT_EQ(c.particle.size(), 2u);
  EXPECT_EQ(c.particle[0], static_cast<std::int32_t>(a));
  EXPECT_EQ(c.particle[1], static_cast<std::int32_t>(b));
  const double cap = single(std::asin(r / D));
  EXPECT_NEAR(c.coverage[0], 2 * cap, 1e-14);
  EXPECT_EQ(c.n_caps[0], 2);
  EXPECT_EQ(c.fallbacks, 1);
  EXPECT_NEAR(c.coverage[1], cap, 2e-4);
  EXPECT_EQ(c.free_lubricant, 1);
  EXPECT_NEAR(c.mean, 1.5 * cap, 1e-4);
  EXPECT_NEAR(c.std, 0.5 * cap, 1e-4);
  EXPECT_EQ(c.fraction_above_half, 0.0);
  EXPECT_EQ(c.histogram[0], 1.0);
}

TEST(Coverage, ThresholdFractionsAndHistogram) {
  // Bulk sphere fully shadowed by six large "lubricant" spheres on the axes
  // (caps of asin(5/5.499) = 65.4 deg > the octahedron's covering radius 54.7 deg),
  // and a bare one.
  auto f = testing::empty_frame(30, 30, 30);
  testing::add_particle(f, io::kBulk, 0.5, 10, 10, 10);
  const double r_huge = 5.0, D_huge = 0.5 + r_huge - 1e-3;
  for (const auto& d : {std::array{1.0, 0.0, 0.0}, std::array{-1.0, 0.0, 0.0}, std::array{0.0, 1.0, 0.0},
                        std::array{0.0, -1.0, 0.0}, std::array{0.0, 0.0, 1.0}, std::array{0.0, 0.0, -1.0}}) {
    testing::add_particle(f, io::kLubricant, r_huge, 10 + D_huge * d[0], 10 + D_huge * d[1],
                          10 + D_huge * d[2]);
  }
  testing::add_particle(f, io::kBulk, 0.5, 2, 2, 2);
  const auto contacts = compute_contacts(f, {});
  CoverageParams params;
  params.histogram_bins = 4;
  const auto c = compute_coverage(f, contacts, params);
  EXPECT_NEAR(c.coverage[0], 1.0, 1e-14);
  EXPECT_EQ(c.coverage[1], 0.0);
  EXPECT_EQ(c.fraction_above_half, 0.5);
  EXPECT_EQ(c.fraction_above_90, 0.5);
  EXPECT_EQ((std::vector<double>{0.5, 0, 0, 0.5}), c.histogram);
}

}  // namespace
}  // namespace powderflow::analysis
