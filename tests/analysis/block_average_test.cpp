#include "analysis/averaging/block_average.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace powderflow::analysis {
namespace {

TEST(BlockAverage, Ar1SeriesMatchesTheKnownVarianceOfTheMean) {
  // x_t = rho x_{t-1} + sqrt(1 - rho^2) e_t has unit variance and
  // tau_int = rho / (1 - rho); for N >> tau, var(mean) = (1 + 2 tau_int) / N.
  const double rho = 0.9;
  const std::int64_t n = 1 << 17;
  const double tau = rho / (1 - rho);
  const double expected_se = std::sqrt((1 + 2 * tau) / static_cast<double>(n));
  double ratio_sum = 0, tau_sum = 0;
  const int replicas = 8;
  for (int seed = 1; seed <= replicas; ++seed) {
    std::mt19937_64 rng(static_cast<std::uint64_t>(seed));
    std::normal_distribution<double> g;
    BlockAverager avg;
    double x = g(rng);
    for (std::int64_t t = 0; t < n; ++t) {
      avg.add(x);
      x = rho * x + std::sqrt(1 - rho * rho) * g(rng);
    }
    const auto e = avg.estimate();
    EXPECT_TRUE(e.plateau);
    EXPECT_EQ(e.n, n);
    EXPECT_LT(std::abs(e.mean), 5 * expected_se);
    // One estimate's own error is ~ sqrt(2 / n_blocks) ~ 10-20 %.
    EXPECT_NEAR(e.std_error / expected_se, 1.0, 0.35);
    ratio_sum += e.std_error / expected_se;
    tau_sum += e.tau_int;
  }
  EXPECT_NEAR(ratio_sum / replicas, 1.0, 0.12);
  EXPECT_NEAR(tau_sum / replicas / tau, 1.0, 0.25);
}

TEST(BlockAverage, UncorrelatedSeriesHasTauNearZero) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(3.0, 2.0);
  BlockAverager avg;
  const int n = 1 << 14;
  for (int t = 0; t < n; ++t) avg.add(g(rng));
  const auto e = avg.estimate();
  EXPECT_NEAR(e.mean, 3.0, 5 * 2.0 / std::sqrt(n));
  EXPECT_NEAR(e.std_error, 2.0 / std::sqrt(n), 0.2 * 2.0 / std::sqrt(n));
  EXPECT_LT(e.tau_int, 0.5);
}

TEST(BlockAverage, AntiCorrelatedSeriesKeepsTheNaiveError) {
  // 0, 1, 0, 1, ...: every block of 2 averages to 0.5 (SE_1 = 0); the
  // reported error must not collapse below SE_0 = sqrt(0.25 n / (n - 1) / n).
  BlockAverager avg;
  const int n = 64;
  for (int t = 0; t < n; ++t) avg.add(t % 2);
  const auto e = avg.estimate();
  EXPECT_EQ(e.mean, 0.5);
  EXPECT_NEAR(e.std_error, std::sqrt(0.25 / (n - 1)), 1e-12);
  EXPECT_EQ(e.tau_int, 0.0);
}

TEST(BlockAverage, ConstantAndTinySeries) {
  BlockAverager c;
  for (int t = 0; t < 10; ++t) c.add(4.0);
  EXPECT_EQ(c.estimate().mean, 4.0);
  EXPECT_EQ(c.estimate().std_error, 0.0);
  BlockAverager one;
  one.add(2.0);
  EXPECT_EQ(one.estimate().mean, 2.0);
  EXPECT_EQ(one.estimate().n, 1);
  // Levels: block sizes 1, 2, 4 ... with halving counts.
  BlockAverager l;
  for (int t = 0; t < 16; ++t) l.add(t);
  const auto levels = l.levels();
  ASSERT_EQ(levels.size(), 4u);
  EXPECT_EQ(levels[2].block_size, 4);
  EXPECT_EQ(levels[2].n_blocks, 4);
  // Level 2 blocks are 1.5, 5.5, 9.5, 13.5: sample variance 80/3, SE = sqrt(80/3/4).
  EXPECT_NEAR(levels[2].std_error, std::sqrt(80.0 / 3 / 4), 1e-12);
}

}  // namespace
}  // namespace powderflow::analysis
