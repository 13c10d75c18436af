#include "analysis/averaging/time_bins.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace powderflow::analysis {
namespace {

TEST(TimeBins, StepsOfTheWidthAverageToTheirLevels) {
  // y = floor((t - 3) / 10) sampled every 1/8 (exact in binary) from t = 3 to
  // 47.875: four whole spans at levels 0..3 and a partial one (level 4, 5 tau).
  std::vector<double> t, y;
  for (int k = 0; k < 360; ++k) {
    t.push_back(3.0 + 0.125 * k);
    y.push_back(static_cast<double>(k / 80));
  }
  const TimeBins b = time_bin_means(t, y, 10.0);
  ASSERT_EQ(b.mean.size(), 5u);
  for (std::size_t k = 0; k < 5; ++k) EXPECT_DOUBLE_EQ(b.mean[k], static_cast<double>(k));
  EXPECT_DOUBLE_EQ(b.time[0], 3.0 + 0.125 * 39.5);   // the span's samples' centre
  EXPECT_DOUBLE_EQ(b.time[4], 3.0 + 0.125 * 339.5);  // the partial span's
}

TEST(TimeBins, IrregularSamplingAndGapsKeepTheMeanOfALinearSeries) {
  // y = 2 t + 1 is linear: each span's mean value is 2 (its mean time) + 1,
  // however its samples are spread; an empty span (the gap) is left out.
  std::vector<double> t, y;
  for (double s = 0.0; s < 20.0; s += 0.048) t.push_back(s);
  for (double s = 30.0; s < 35.0; s += 0.1) t.push_back(s);
  for (const double s : t) y.push_back(2.0 * s + 1.0);
  const TimeBins b = time_bin_means(t, y, 5.0);
  ASSERT_EQ(b.mean.size(), 5u);  // [0,5) [5,10) [10,15) [15,20) [30,35)
  for (std::size_t k = 0; k < b.mean.size(); ++k) EXPECT_NEAR(b.mean[k], 2.0 * b.time[k] + 1.0, 1e-9);
  EXPECT_GT(b.time[4], 30.0);
}

TEST(TimeBins, RejectsMismatchedDecreasingOrZeroWidth) {
  EXPECT_THROW(time_bin_means({0, 1}, {0}, 1.0), std::invalid_argument);
  EXPECT_THROW(time_bin_means({0, 2, 1}, {0, 0, 0}, 1.0), std::invalid_argument);
  EXPECT_THROW(time_bin_means({0, 1}, {0, 0}, 0.0), std::invalid_argument);
  EXPECT_TRUE(time_bin_means({}, {}, 1.0).mean.empty());
}

}  // namespace
}  // namespace powderflow::analysis
