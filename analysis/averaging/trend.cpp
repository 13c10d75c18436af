#include "analysis/averaging/trend.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "analysis/averaging/block_average.h"

namespace powderflow::analysis {

Trend linear_trend(const std::vector<double>& time, const std::vector<double>& value) {
  if (time.size() != value.size()) {
    throw std::invalid_argument("linear_trend: " + std::to_string(time.size()) + " times but " +
                                std::to_string(value.size()) + " values");
  }
  if (time.size() < 3) throw std::invalid_argument("linear_trend: needs at least 3 samples");
  const auto finite = [](double x) { return std::isfinite(x); };
  if (!std::all_of(time.begin(), time.end(), finite) || !std::all_of(value.begin(), value.end(), finite)) {
    throw std::invalid_argument("linear_trend: a time or value is not finite");
  }
  const auto n = static_cast<double>(time.size());
  Trend out;
  out.n = static_cast<std::int64_t>(time.size());
  for (std::size_t k = 0; k < time.size(); ++k) {
    out.mean_time += time[k] / n;
    out.mean_value += value[k] / n;
  }
  double stt = 0, sty = 0;
  for (std::size_t k = 0; k < time.size(); ++k) {
    stt += (time[k] - out.mean_time) * (time[k] - out.mean_time);
    sty += (time[k] - out.mean_time) * (value[k] - out.mean_value);
  }
  if (!(stt > 0)) throw std::invalid_argument("linear_trend: every sample has the same time");
  out.slope = sty / stt;

  BlockAverager residuals;
  double srr = 0;
  for (std::size_t k = 0; k < time.size(); ++k) {
    const double r = value[k] - out.mean_value - out.slope * (time[k] - out.mean_time);
    residuals.add(r);
    srr += r * r;
  }
  out.inefficiency = std::max(1.0, 1.0 + 2.0 * residuals.estimate().tau_int);
  out.std_error = std::sqrt(out.inefficiency * srr / (n - 2) / stt);
  return out;
}

}  // namespace powderflow::analysis
