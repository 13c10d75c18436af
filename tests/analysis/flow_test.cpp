#include "analysis/flow/flow.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "tests/analysis/analysis_test_frames.h"

namespace powderflow::analysis {
namespace {

constexpr double kPi = std::numbers::pi;

// A bed layer (centres z = 0.5) under M mobile simple-cubic layers at z = k + 1.5.
io::Frame layered(int m, double (*vx_of_layer)(int)) {
  auto f = testing::empty_frame(4, 4, m + 2.0);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      testing::add_particle(f, io::kBed, 0.5, i + 0.5, j + 0.5, 0.5);
      for (int k = 0; k < m; ++k)
        testing::add_particle(f, io::kBulk, 0.5, i + 0.5, j + 0.5, k + 1.5, vx_of_layer(k));
    }
  return f;
}

FlowResult flow_of(const io::Frame& f, double width) {
  const auto grid = make_slab_grid(0, f.box.hi[2] + 1, width);
  return compute_flow(compute_packing(f, grid), compute_velocity_profile(f, grid), bed_top(f),
                      f.box.length(1), {});
}

// Only mobile particles whose centre is below the bed's bottom (here z = 0)
// fell out of the chute; one inside the bed layer or on its bottom has not.
TEST(Flow, DropFallenRemovesOnlyWhatIsBelowTheBed) {
  auto f = layered(1, [](int) { return 0.3; });
  const std::size_t in_bed = testing::add_particle(f, io::kLubricant, 0.05, 1.0, 1.0, 0.2);
  testing::add_particle(f, io::kLubricant, 0.05, 2.0, 1.0, -0.3);
  const std::size_t on_bottom = testing::add_particle(f, io::kLubricant, 0.05, 2.0, 2.0, 0.0);
  testing::add_particle(f, io::kBulk, 0.5, 2.0, 2.0, -5.0);
  const io::Frame before = f;
  EXPECT_EQ(drop_fallen(f), 2u);
  ASSERT_EQ(f.particles.size(), before.particles.size() - 2);
  EXPECT_EQ(f.particles.id[in_bed], before.particles.id[in_bed]) << "order kept";
  EXPECT_EQ(f.particles.id.back(), before.particles.id[on_bottom]);
  EXPECT_EQ(f.particles.z.back(), 0.0);
  EXPECT_EQ(f.particles.species.back(), io::kLubricant);
  EXPECT_EQ(drop_fallen(f), 0u);

  auto no_bed = testing::empty_frame(4, 4, 4);
  testing::add_particle(no_bed, io::kBulk, 0.5, 1.0, 1.0, -3.0);
  EXPECT_EQ(drop_fallen(no_bed), 0u) << "no bed: nothing to fall out of";
}

TEST(Flow, PlugFlowRateSurfaceAndThickness) {
  const int m = 6;
  const auto f = layered(m, [](int) { return 0.7; });
  const auto r = flow_of(f, 1.0);
  EXPECT_NEAR(r.base, 1.0, 1e-14);
  EXPECT_NEAR(r.phi_reference, kPi / 6, 1e-12);
  EXPECT_NEAR(r.free_surface, 1.0 + m, 1e-12);  // phi drops from pi/6 to 0 across the top bin edge
  EXPECT_NEAR(r.surface_velocity, 0.7, 1e-12);
  EXPECT_NEAR(r.layer_bottom, 1.0, 1e-12);
  EXPECT_NEAR(r.thickness, m, 1e-12);
  // Q = L_y int phi v dz = sum_i V_i v_i / L_x = 16 m (pi/6) 0.7 / 4.
  EXPECT_NEAR(r.flow_rate, 16 * m * kPi / 6 * 0.7 / 4, 1e-12);
  // The layer read as solid: L_y h v, larger than Q_p by 1 / phi.
  EXPECT_NEAR(r.layer_flow_rate, 4 * m * 0.7, 1e-12);
}

TEST(Flow, ShearedLayerOverAStagnantBase) {
  // Layers 0..2 at rest, layers k >= 3 at v = k - 2: the layer bottom is where
  // v = 0.05 v_s between bin centres 3.5 (v = 0) and 4.5 (v = 1).
  const int m = 8;
  const auto f = layered(m, [](int k) { return k < 3 ? 0.0 : k - 2.0; });
  const auto r = flow_of(f, 1.0);
  const double v_s = m - 1 - 2.0;  // top layer's velocity (no data above it)
  EXPECT_NEAR(r.surface_velocity, v_s, 1e-12);
  EXPECT_NEAR(r.layer_bottom, 3.5 + 0.05 * v_s, 1e-12);
  EXPECT_NEAR(r.thickness, 1.0 + m - (3.5 + 0.05 * v_s), 1e-12);
  double sum = 0;
  for (int k = 3; k < m; ++k) sum += k - 2.0;
  EXPECT_NEAR(r.flow_rate, 16 * kPi / 6 * sum / 4, 1e-12);
  // From z_b: the quarter bin [3.75, 4] at rest, then one bin per moving layer.
  EXPECT_NEAR(r.layer_flow_rate, 4 * sum, 1e-12);
}

TEST(Flow, ALayerThatDilatesAtTheSameVelocitiesKeepsItsLayerFlowRate) {
  // One sphere in four per layer: phi and Q_p fall to a quarter, while the
  // surface (half of the layer's own phi_ref), the velocities and so the
  // paper's width x thickness reading stay as in the dense layer.
  const int m = 5;
  const auto velocity = [](int k) { return 0.5 + 0.3 * k; };
  auto dense = testing::empty_frame(4, 4, m + 2.0), dilute = dense;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      for (auto* f : {&dense, &dilute}) testing::add_particle(*f, io::kBed, 0.5, i + 0.5, j + 0.5, 0.5);
      for (int k = 0; k < m; ++k) {
        testing::add_particle(dense, io::kBulk, 0.5, i + 0.5, j + 0.5, k + 1.5, velocity(k));
        if (i % 2 == 0 && j % 2 == 0)
          testing::add_particle(dilute, io::kBulk, 0.5, i + 0.5, j + 0.5, k + 1.5, velocity(k));
      }
    }
  const auto a = flow_of(dense, 1.0), b = flow_of(dilute, 1.0);
  EXPECT_NEAR(b.flow_rate, a.flow_rate / 4, 1e-12);
  EXPECT_NEAR(b.thickness, a.thickness, 1e-12);
  double sum = 0;
  for (int k = 0; k < m; ++k) sum += velocity(k);
  EXPECT_NEAR(a.layer_flow_rate, 4 * sum, 1e-12);
  EXPECT_NEAR(b.layer_flow_rate, a.layer_flow_rate, 1e-12);
}

TEST(Flow, LayerFlowRateInterpolatesAcrossABinWithoutBulk) {
  // Layers k = 0, 1, 3, 4 at v = k + 1 (none at k = 2): the empty bin [3, 4]
  // takes v = 3 from its neighbours' centres, so the integral is 1 + ... + 5.
  auto f = testing::empty_frame(4, 4, 7);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      testing::add_particle(f, io::kBed, 0.5, i + 0.5, j + 0.5, 0.5);
      for (const int k : {0, 1, 3, 4})
        testing::add_particle(f, io::kBulk, 0.5, i + 0.5, j + 0.5, k + 1.5, k + 1.0);
    }
  const auto r = flow_of(f, 1.0);
  ASSERT_NEAR(r.layer_bottom, 1.0, 1e-12);
  ASSERT_NEAR(r.free_surface, 6.0, 1e-12);
  EXPECT_NEAR(r.layer_flow_rate, 4 * 15.0, 1e-12);
}

TEST(Flow, SlipIsTheVelocityOfTheBulkTouchingTheBed) {
  // Layer 0 (z in [1, 2], on the bed top b = 1) moves at 2, layer k at 2 + k:
  // a sheared layer sliding on the bed. The bins within d_p/2 of b hold only
  // layer 0, at either binning; a plug slides at its own speed, a layer
  // resting on the bed does not slip, and bulk held off the bed has no slip.
  const auto sliding = layered(6, [](int k) { return 2.0 + k; });
  for (const double width : {1.0, 0.1}) {
    const auto r = flow_of(sliding, width);
    EXPECT_NEAR(r.slip_velocity, 2.0, 1e-12) << "bin width " << width;
  }
  EXPECT_NEAR(flow_of(layered(4, [](int) { return 0.7; }), 0.1).slip_velocity, 0.7, 1e-12);
  EXPECT_NEAR(flow_of(layered(8, [](int k) { return k < 3 ? 0.0 : k - 2.0; }), 0.1).slip_velocity, 0.0,
              1e-12);
  auto floating = testing::empty_frame(4, 4, 6);
  testing::add_particle(floating, io::kBed, 0.5, 0.5, 0.5, 0.5);
  testing::add_particle(floating, io::kBulk, 0.5, 2, 2, 3.5, 1.0);
  EXPECT_TRUE(std::isnan(flow_of(floating, 0.1).slip_velocity));
}

TEST(Flow, FlowRateIsTheVolumeFluxForAnyBinning) {
  // Fine bins and a polydisperse, sheared random-ish packing: Q = sum V v / L_x.
  auto f = testing::empty_frame(5, 5, 8);
  double expected = 0;
  for (int k = 0; k < 50; ++k) {
    const double r = 0.425 + 0.003 * k, z = 0.6 + 0.13 * k;
    testing::add_particle(f, io::kBulk, r, 0.1 * k, 0.07 * k, z, 0.5 * z);
    expected += 4.0 / 3 * kPi * r * r * r * 0.5 * z / 5;
  }
  testing::add_particle(f, io::kLubricant, 0.05, 1, 1, 1, 10.0);  // lubricant does not count
  const auto r = flow_of(f, 0.05);
  EXPECT_NEAR(r.flow_rate, expected, 1e-12 * expected);
}

}  // namespace
}  // namespace powderflow::analysis
