#include "analysis/averaging/steady_state.h"

#include <gtest/gtest.h>

#include <cmath>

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
  // Tolerance below the oscillation: not steady.
  EXPECT_FALSE(detect_steady_state(t, ke, {5.0, 0.002}).found);
  // A window longer than the steady part: not found.
  EXPECT_FALSE(detect_steady_state(t, ke, {18.0, 0.01}).found);
  std::vector<double> ramp;
  for (const double x : t) ramp.push_back(1 + x);
  EXPECT_FALSE(detect_steady_state(t, ramp, {5.0, 0.01}).found);
}

TEST(SteadyState, InstantsAreUniform) {
  EXPECT_EQ(select_instants(10, 5, 0), (std::vector<std::size_t>{10, 11, 12, 13, 14}));
  EXPECT_EQ(select_instants(10, 5, 9), (std::vector<std::size_t>{10, 11, 12, 13, 14}));
  EXPECT_EQ(select_instants(0, 101, 5), (std::vector<std::size_t>{0, 25, 50, 75, 100}));
  EXPECT_EQ(select_instants(0, 11, 3), (std::vector<std::size_t>{0, 5, 10}));
}

}  // namespace
}  // namespace powderflow::analysis
