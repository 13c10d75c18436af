#include "analysis/averaging/steady_state.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

namespace powderflow::analysis {
namespace {

TEST(SteadyState, FindsTheStepAndRejectsARamp) {
  std::vector<double> t, ke;
  for (int k = 0; k <= 200; ++k) {
    t.push_back(0.1 * k);
    ke.push_back(t.back() < 3.0 - 1e-9 ? 2.0 : 1.0 + 0.004 * std::sin(7 * t.back()));
  }
  const auto s = detect_steady_state(t, ke, {5.0, 0.01});
  ASSERT_TRUE(s.found);
  EXPECT_EQ(s.first, 30u);
  EXPECT_NEAR(s.time, 3.0, 1e-12);
  // Tolerance below the oscillation: not steady sample by sample, but the
  // means of five 1-tau spans of a 0.4 % oscillation lie within 0.2 %.
  EXPECT_FALSE(detect_steady_state(t, ke, {5.0, 0.002, 1}).found);
  EXPECT_TRUE(detect_steady_state(t, ke, {5.0, 0.002, 5}).found);
  // A window longer than the steady part: not found.
  EXPECT_FALSE(detect_steady_state(t, ke, {18.0, 0.01}).found);
  std::vector<double> ramp;
  for (const double x : t) ramp.push_back(1 + x);
  EXPECT_FALSE(detect_steady_state(t, ramp, {5.0, 0.01}).found);
}

// Sample noise of +-5 % (a 180-particle flow's kinetic energy) defeats the
// literal 1 % band; span means see through it, and still reject a drift of
// 7-10 % per window (span means lie 0.4 window-drifts off the mean: drift
// beyond 2.5 % per window fails even without noise).
TEST(SteadyState, SpanMeansSeeThroughNoiseButNotThroughDrift) {
  std::vector<double> t, noisy, drifting;
  std::uint32_t state = 12345;
  for (int k = 0; k <= 2000; ++k) {
    state = state * 1664525u + 1013904223u;  // LCG: reproducible noise in [-1, 1)
    const double u = static_cast<double>(state >> 8) / static_cast<double>(1u << 23) - 1.0;
    t.push_back(0.01 * k);
    noisy.push_back(1.0 + 0.05 * u);
    drifting.push_back(1.0 + 0.02 * t.back() + 0.05 * u);
  }
  EXPECT_FALSE(detect_steady_state(t, noisy, {5.0, 0.01, 1}).found);
  const auto s = detect_steady_state(t, noisy, {5.0, 0.01, 5});
  ASSERT_TRUE(s.found);
  EXPECT_EQ(s.first, 0u);
  EXPECT_FALSE(detect_steady_state(t, drifting, {5.0, 0.01, 5}).found);
}

TEST(SteadyState, InstantsAreUniform) {
  EXPECT_EQ(select_instants(10, 5, 0), (std::vector<std::size_t>{10, 11, 12, 13, 14}));
  EXPECT_EQ(select_instants(10, 5, 9), (std::vector<std::size_t>{10, 11, 12, 13, 14}));
  EXPECT_EQ(select_instants(0, 101, 5), (std::vector<std::size_t>{0, 25, 50, 75, 100}));
  EXPECT_EQ(select_instants(0, 11, 3), (std::vector<std::size_t>{0, 5, 10}));
}

// MSER-5: a transient of 5 sigma for the first 300 of 2000 samples is cut at
// its end (to within a batch or two: the noise decides the last few); the
// same noise alone is hardly cut; a ramp has no stationary tail (the least
// statistic sits at the half-way limit); a relaxation exp(-t/tau) is cut
// where it has fallen to about the noise.
TEST(Mser, CutsTheTransientAndNothingElse) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<double> step(2000), flat(2000), ramp(2000), relax(2000);
  for (std::size_t i = 0; i < step.size(); ++i) {
    const double e = noise(rng);
    step[i] = (i < 300 ? 5.0 : 0.0) + e;
    flat[i] = 100.0 + e;  // an offset: the statistic must not care
    ramp[i] = 1e-3 * static_cast<double>(i) + 0.01 * e;
    relax[i] = 16000.0 + 20.0 * std::exp(-static_cast<double>(i) / 100.0) + e;
  }
  const Truncation s = mser_truncation(step);
  EXPECT_EQ(s.batches, 400u);
  EXPECT_GE(s.first, 295u);
  EXPECT_LE(s.first, 320u);
  EXPECT_FALSE(s.at_limit);
  const Truncation f = mser_truncation(flat);
  EXPECT_LT(f.first, 200u);  // < 10 % of a stationary series
  EXPECT_FALSE(f.at_limit);
  const Truncation r = mser_truncation(ramp);
  EXPECT_TRUE(r.at_limit);
  EXPECT_EQ(r.first, 1000u);
  // 20 exp(-i/100) drops below the batch-mean noise (1/sqrt(5) = 0.45) at i = 380.
  const Truncation x = mser_truncation(relax);
  EXPECT_GE(x.first, 250u);
  EXPECT_LE(x.first, 500u);
  EXPECT_FALSE(x.at_limit);
  // Too short for four batches: nothing cut; batch 0 is refused.
  EXPECT_EQ(mser_truncation(std::vector<double>(19, 1.0)).first, 0u);
  EXPECT_THROW(mser_truncation(step, 0), std::invalid_argument);
}

}  // namespace
}  // namespace powderflow::analysis
