// Means of a time series over consecutive spans of equal length, for charts
// of slow drifts (the sweep report's series over the window): the instants'
// scatter hides a change of a few per cent, a mean over 10 tau does not.
#pragma once

#include <vector>

namespace powderflow::analysis {

struct TimeBins {
  std::vector<double> time;  // mean time of each span's samples
  std::vector<double> mean;  // mean value of each span's samples
};

// Spans [t_0 + k width, t_0 + (k + 1) width) from the first sample's time t_0;
// spans without samples are left out, a last partial span is kept (its time
// is its samples' mean, so it plots where its data are). time must be
// non-decreasing and as long as value; width > 0.
TimeBins time_bin_means(const std::vector<double>& time, const std::vector<double>& value, double width);

}  // namespace powderflow::analysis
