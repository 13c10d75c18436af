// Least-squares slope of a correlated time series, for telling a flow that
// still accelerates from a steady one: the kinetic-energy band and the
// window's halves say "drifting", the slope says by how much per tau.
//
// The standard error inflates the white-noise one, s / sqrt(sum (t - t_mean)^2)
// with s^2 = sum r^2 / (n - 2), by the statistical inefficiency g = 1 + 2 tau_int
// of the residuals r (block averaging, block_average.h): correlated scatter
// about the line carries fewer independent samples (docs/analysis.md "Trend").
#pragma once

#include <cstdint>
#include <vector>

namespace powderflow::analysis {

struct Trend {
  double slope = 0;      // units of value per unit of time
  double std_error = 0;  // of the slope, residual correlation included
  double mean_time = 0;  // the line passes through (mean_time, mean_value)
  double mean_value = 0;
  double inefficiency = 1;  // g of the residuals (>= 1)
  std::int64_t n = 0;
};

// time and value of equal length >= 3, finite, time not all equal; otherwise
// std::invalid_argument saying which.
Trend linear_trend(const std::vector<double>& time, const std::vector<double>& value);

}  // namespace powderflow::analysis
