#include "analysis/profiles/profiles.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/analysis/analysis_test_frames.h"

namespace powderflow::analysis {
namespace {

TEST(VelocityProfile, PlugFlowIsUniformAndCold) {
  auto f = testing::cubic_lattice(4, 5, 1.0, 0.5, false);
  for (auto& v : f.particles.vx) v = 0.8;
  const auto prof = compute_velocity_profile(f, make_slab_grid(0, 6, 0.1));
  for (int b = 0; b < prof.grid.n_bins; ++b) {
    const auto k = static_cast<std::size_t>(b);
    if (prof.grid.z_hi() > 5 && prof.grid.lower(b) >= 5) {
      EXPECT_TRUE(std::isnan(prof.vx[io::kBulk][k]));  // above the lattice: no mass
      continue;
    }
    EXPECT_NEAR(prof.vx[io::kBulk][k], 0.8, 1e-14);
    EXPECT_NEAR(prof.temperature[io::kBulk][k], 0.0, 1e-14);
  }
}

TEST(VelocityProfile, LinearShearOfLayersAndTemperatureOfAlternatingSpins) {
  // Layer k moves at v_x = 0.3 (k + 0.5); neighbours in x alternate v_y = +-w,
  // so every bin has equal mass at +w and -w: T = w^2 / 3.
  auto f = testing::cubic_lattice(4, 5, 1.0, 0.5, false);
  const double w = 0.2;
  auto& p = f.particles;
  for (std::size_t k = 0; k < p.size(); ++k) {
    p.vx[k] = 0.3 * p.z[k];
    p.vy[k] = (static_cast<int>(p.x[k]) % 2 == 0) ? w : -w;
  }
  const auto prof = compute_velocity_profile(f, make_slab_grid(0, 5, 1.0));
  for (int b = 0; b < 5; ++b) {
    const auto k = static_cast<std::size_t>(b);
    EXPECT_NEAR(prof.vx[io::kBulk][k], 0.3 * (b + 0.5), 1e-13);
    EXPECT_NEAR(prof.temperature[io::kBulk][k], w * w / 3, 1e-13);
    EXPECT_NEAR(prof.mass[io::kBulk][k], 16.0, 1e-12);  // 16 spheres of unit mass per layer
  }
}

TEST(VelocityProfile, SpeciesAreSeparate) {
  auto f = testing::empty_frame(5, 5, 5);
  testing::add_particle(f, io::kBulk, 0.5, 1, 1, 1, 2.0);
  testing::add_particle(f, io::kLubricant, 0.05, 3, 3, 1, -1.0);
  const auto prof = compute_velocity_profile(f, make_slab_grid(0, 2, 2.0));
  EXPECT_NEAR(prof.vx[io::kBulk][0], 2.0, 1e-14);
  EXPECT_NEAR(prof.vx[io::kLubricant][0], -1.0, 1e-14);
  EXPECT_TRUE(std::isnan(prof.vx[io::kBed][0]));
}

}  // namespace
}  // namespace powderflow::analysis
