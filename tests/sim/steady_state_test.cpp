// Steady-state detection (sim/steady_state.h) on synthetic kinetic-energy series.
#include "sim/steady_state.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <optional>
#include <stdexcept>

namespace powderflow::sim {
namespace {

TEST(SteadyStateDetector, ConstantEnergyIsSteadyOnceAWindowIsCovered) {
  SteadyStateDetector d(1.0, 0.01);
  for (int k = 0; k < 10; ++k) EXPECT_FALSE(d.add(0.1 * k, 5.0)) << k;
  EXPECT_TRUE(d.add(1.0, 5.0));
  ASSERT_TRUE(d.start_time());
  EXPECT_DOUBLE_EQ(*d.start_time(), 0.0);
  EXPECT_FALSE(d.add(1.1, 5.0)) << "reported once";
}

TEST(SteadyStateDetector, GrowthThenPlateauStartsAtThePlateau) {
  SteadyStateDetector d(1.0, 0.01);
  std::optional<double> detected_at;
  for (int k = 0; k <= 400; ++k) {
    const double t = 0.01 * k;
    // Rises until t = 2, then fluctuates by +-0.5 %.
    const double ke = t < 2.0 ? 1.0 + t : 3.0 * (1.0 + 0.005 * std::sin(37.0 * t));
    if (d.add(t, ke)) detected_at = t;
  }
  // The end of the ramp (KE >= 2.97) already lies within 1 % of the plateau's
  // mean: the window may start up to 0.03 tau before t = 2.
  ASSERT_TRUE(detected_at);
  EXPECT_NEAR(*detected_at, 2.985, 0.025);
  EXPECT_NEAR(*d.start_time(), 1.985, 0.025);
}

TEST(SteadyStateDetector, FluctuationsBeyondTheBandAreNotSteady) {
  SteadyStateDetector d(1.0, 0.01);
  for (int k = 0; k <= 300; ++k) {
    const double t = 0.01 * k;
    EXPECT_FALSE(d.add(t, 3.0 * (1.0 + 0.05 * std::sin(37.0 * t))));
  }
}

// +-5 % sample noise (a 180-particle flow) never passes the literal band;
// the means of five spans do, and a 7-10 % drift per window still fails them.
TEST(SteadyStateDetector, SpanMeansSeeThroughNoiseButNotThroughDrift) {
  SteadyStateDetector literal(5.0, 0.01, 1), spans(5.0, 0.01, 5), drift(5.0, 0.01, 5);
  std::uint32_t state = 12345;
  bool literal_steady = false, drift_steady = false;
  std::optional<double> detected_at;
  for (int k = 0; k <= 2000; ++k) {
    state = state * 1664525u + 1013904223u;
    const double u = static_cast<double>(state >> 8) / static_cast<double>(1u << 23) - 1.0;
    const double t = 0.01 * k;
    literal_steady |= literal.add(t, 1.0 + 0.05 * u);
    if (spans.add(t, 1.0 + 0.05 * u)) detected_at = t;
    drift_steady |= drift.add(t, 1.0 + 0.02 * t + 0.05 * u);
  }
  EXPECT_FALSE(literal_steady);
  ASSERT_TRUE(detected_at);
  EXPECT_NEAR(*detected_at, 5.0, 1e-9) << "steady as soon as one window is covered";
  EXPECT_EQ(*spans.start_time(), 0.0);
  EXPECT_FALSE(drift_steady);
  EXPECT_THROW(SteadyStateDetector(5.0, 0.01, 0), std::invalid_argument);
}

TEST(SteadyStateDetector, RestoredDetectorDecidesLikeTheOriginal) {
  SteadyStateDetector a(1.0, 0.01);
  for (int k = 0; k < 150; ++k) a.add(0.01 * k, 1.0 + 0.01 * k);
  SteadyStateDetector b(1.0, 0.01);
  b.deserialize(a.serialize());
  for (int k = 150; k < 500; ++k) {
    const double t = 0.01 * k, ke = t < 2.5 ? 1.0 + t : 3.5;
    EXPECT_EQ(a.add(t, ke), b.add(t, ke));
  }
  ASSERT_TRUE(a.start_time());
  EXPECT_EQ(a.start_time(), b.start_time());
}

}  // namespace
}  // namespace powderflow::sim
