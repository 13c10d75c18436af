#include "analysis/packing/packing.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "tests/analysis/analysis_test_frames.h"

namespace powderflow::analysis {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(SphereSlabVolume, WholeHalfAndCap) {
  const double a = 0.7;
  EXPECT_NEAR(sphere_slab_volume(a, 1.0, -5, 5), 4.0 / 3 * kPi * a * a * a, 1e-14);
  EXPECT_NEAR(sphere_slab_volume(a, 1.0, 1.0, 5), 2.0 / 3 * kPi * a * a * a, 1e-14);
  const double h = 0.2;  // cap of height h: pi h^2 (3a - h) / 3
  EXPECT_NEAR(sphere_slab_volume(a, 1.0, 1.0 + a - h, 9), kPi * h * h * (3 * a - h) / 3, 1e-14);
  EXPECT_EQ(sphere_slab_volume(a, 1.0, 2.0, 3.0), 0.0);
}

TEST(Packing, SimpleCubicLayersArePiOverSix) {
  // Touching spheres, pitch 1, layers centred in unit bins: phi = pi/6 per bin.
  const auto f = testing::cubic_lattice(4, 5, 1.0, 0.5, false);
  const auto p = compute_packing(f, make_slab_grid(0, 5, 1.0));
  ASSERT_EQ(p.grid.n_bins, 5);
  for (const double phi : p.phi[io::kBulk]) EXPECT_NEAR(phi, kPi / 6, 1e-13);
  // Thin bins: one layer's slab volumes, pi [u/4 - u^3/3] over the bin, per unit area.
  const auto thin = compute_packing(f, make_slab_grid(0, 5, 0.05));
  for (int b = 0; b < thin.grid.n_bins; ++b) {
    const double z1 = thin.grid.lower(b);
    const double u1 = std::max(-0.5, z1 - std::floor(z1 + 1e-9) - 0.5), u2 = std::min(0.5, u1 + 0.05);
    const double expected = kPi * ((0.25 * u2 - u2 * u2 * u2 / 3) - (0.25 * u1 - u1 * u1 * u1 / 3)) / 0.05;
    EXPECT_NEAR(thin.phi[io::kBulk][static_cast<std::size_t>(b)], expected, 1e-12);
  }
}

TEST(Packing, FccInteriorBinsArePiOverThreeRootTwo) {
  // FCC cubic cell a = 1, radius 1/(2 sqrt 2); any window of one period in z
  // holds exactly the lattice's packing fraction.
  const double a = 1.0, r = a / (2 * std::sqrt(2.0));
  const int n = 4, m = 6;
  auto f = testing::empty_frame(n * a, n * a, m * a);
  const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < m; ++k)
        for (const auto& s : basis)
          testing::add_particle(f, io::kBulk, r, (i + s[0]) * a, (j + s[1]) * a, (k + s[2] + 0.1) * a);
  const auto p = compute_packing(f, make_slab_grid(0, m * a, a));
  for (int b = 1; b < m - 1; ++b)
    EXPECT_NEAR(p.phi[io::kBulk][static_cast<std::size_t>(b)], kPi / (3 * std::sqrt(2.0)), 1e-12);
}

TEST(Packing, VolumeIsConservedPerSpecies) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  auto f = testing::empty_frame(5, 5, 8);
  for (int k = 0; k < 200; ++k)
    testing::add_particle(f, io::kBulk, 0.425 + 0.15 * u(rng), 5 * u(rng), 5 * u(rng), 8 * u(rng));
  for (int k = 0; k < 2000; ++k)
    testing::add_particle(f, io::kLubricant, 0.05, 5 * u(rng), 5 * u(rng), 8 * u(rng));
  for (int k = 0; k < 25; ++k) testing::add_particle(f, io::kBed, 0.5, k % 5 + 0.5, k / 5 + 0.5, -0.2);
  const auto p = compute_packing(f, make_slab_grid(0, 7.5, 0.13));
  for (int s = 0; s < io::kNumSpecies; ++s) {
    double expected = 0;
    for (std::size_t k = 0; k < f.particles.size(); ++k) {
      if (f.particles.species[k] == s) expected += 4.0 / 3 * kPi * std::pow(f.particles.radius[k], 3);
    }
    double in_bins = 0;
    for (const double phi : p.phi[static_cast<std::size_t>(s)]) in_bins += phi * p.grid.bin_width * 25;
    EXPECT_NEAR(p.volume[static_cast<std::size_t>(s)], expected, 1e-10 * expected);
    EXPECT_GT(p.volume_outside[static_cast<std::size_t>(s)], 0);  // every species pokes out of [0, 7.54]
    EXPECT_NEAR(in_bins + p.volume_outside[static_cast<std::size_t>(s)], expected, 1e-10 * expected);
  }
  for (int b = 0; b < p.grid.n_bins; ++b) {
    const auto k = static_cast<std::size_t>(b);
    EXPECT_DOUBLE_EQ(p.phi_mobile[k], p.phi[io::kBulk][k] + p.phi[io::kLubricant][k]);
  }
}

}  // namespace
}  // namespace powderflow::analysis
