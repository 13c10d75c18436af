#include "analysis/averaging/trend.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

namespace powderflow::analysis {
namespace {

TEST(Trend, ALineComesOutExactlyWithNoError) {
  std::vector<double> t(50), y(50);
  for (std::size_t k = 0; k < t.size(); ++k) t[k] = 20.0 + 0.1 * static_cast<double>(k);
  for (std::size_t k = 0; k < t.size(); ++k) y[k] = 0.15 * t[k] - 3.0;
  const Trend tr = linear_trend(t, y);
  EXPECT_NEAR(tr.slope, 0.15, 1e-12);
  EXPECT_NEAR(tr.mean_value, 0.15 * tr.mean_time - 3.0, 1e-12);
  EXPECT_LT(tr.std_error, 1e-10);
  EXPECT_EQ(tr.n, 50);
}

// Fraction of realisations whose slope lies within 2 standard errors of the
// true one (95 % for a correct error bar), for noise x_k = phi x_(k-1) + e_k.
double coverage_of_two_errors(double phi, double* mean_inefficiency) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  const int realisations = 300, n = 2000;
  int inside = 0;
  double g = 0;
  for (int r = 0; r < realisations; ++r) {
    std::vector<double> t, y;
    double x = noise(rng) / std::sqrt(1 - phi * phi);
    for (int k = 0; k < n; ++k) {
      x = phi * x + noise(rng);
      t.push_back(0.1 * k);
      y.push_back(5.0 - 0.02 * t.back() + x);
    }
    const Trend tr = linear_trend(t, y);
    if (std::abs(tr.slope + 0.02) < 2 * tr.std_error) ++inside;
    g += tr.inefficiency / realisations;
  }
  *mean_inefficiency = g;
  return static_cast<double>(inside) / realisations;
}

TEST(Trend, WhiteNoiseErrorBarsCoverTheTrueSlope) {
  double g = 0;
  const double covered = coverage_of_two_errors(0.0, &g);
  EXPECT_GT(covered, 0.90);  // 95 % expected; 300 realisations: sd 1.3 %
  EXPECT_LT(covered, 0.99);  // not inflated for nothing
  EXPECT_LT(g, 1.5);
}

TEST(Trend, CorrelatedNoiseInflatesTheErrorBar) {
  // AR(1) with phi = 0.9: g = (1 + phi) / (1 - phi) = 19. The white-noise
  // error would cover the slope in ~35 % of the realisations.
  double g = 0;
  const double covered = coverage_of_two_errors(0.9, &g);
  EXPECT_GT(covered, 0.85);
  EXPECT_GT(g, 15.0);
  EXPECT_LT(g, 24.0);
}

TEST(Trend, RejectsShortMismatchedNonFiniteOrOneTime) {
  EXPECT_THROW(linear_trend({0, 1}, {0, 1}), std::invalid_argument);
  EXPECT_THROW(linear_trend({0, 1, 2}, {0, 1}), std::invalid_argument);
  EXPECT_THROW(linear_trend({0, 1, 2}, {0, std::nan(""), 1}), std::invalid_argument);
  EXPECT_THROW(linear_trend({0, 1, std::numeric_limits<double>::infinity()}, {0, 1, 2}),
               std::invalid_argument);
  EXPECT_THROW(linear_trend({1, 1, 1}, {0, 1, 2}), std::invalid_argument);
}

}  // namespace
}  // namespace powderflow::analysis
