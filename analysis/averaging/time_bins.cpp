#include "analysis/averaging/time_bins.h"

#include <cmath>
#include <cstddef>
#include <stdexcept>

namespace powderflow::analysis {

TimeBins time_bin_means(const std::vector<double>& time, const std::vector<double>& value, double width) {
  if (time.size() != value.size()) throw std::invalid_argument("time_bin_means: time and value differ in length");
  if (!(width > 0.0)) throw std::invalid_argument("time_bin_means: width must be > 0");
  TimeBins out;
  if (time.empty()) return out;
  const double t0 = time.front();
  double sum_t = 0.0, sum_v = 0.0;
  std::size_t count = 0;
  double bin = 0.0;
  const auto close = [&] {
    if (count == 0) return;
    out.time.push_back(sum_t / static_cast<double>(count));
    out.mean.push_back(sum_v / static_cast<double>(count));
    sum_t = sum_v = 0.0;
    count = 0;
  };
  for (std::size_t k = 0; k < time.size(); ++k) {
    if (k > 0 && time[k] < time[k - 1]) throw std::invalid_argument("time_bin_means: time decreases");
    const double b = std::floor((time[k] - t0) / width);
    if (b != bin) {
      close();
      bin = b;
    }
    sum_t += time[k];
    sum_v += value[k];
    ++count;
  }
  close();
  return out;
}

}  // namespace powderflow::analysis
