#include "analysis/averaging/steady_state.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <stdexcept>

namespace powderflow::analysis {

SteadyState detect_steady_state(const std::vector<double>& time, const std::vector<double>& kinetic_energy,
                                const SteadyStateParams& params) {
  if (time.size() != kinetic_energy.size())
    throw std::invalid_argument("time and KE series differ in length");
  if (!(params.window > 0) || !(params.tolerance > 0) || params.blocks < 1) {
    throw std::invalid_argument("steady-state window and tolerance must be > 0, blocks >= 1");
  }
  const std::size_t n = time.size();
  std::vector<double> prefix(n + 1, 0.0);  // for span means
  for (std::size_t k = 0; k < n; ++k) prefix[k + 1] = prefix[k] + kinetic_energy[k];
  // Span k of [s, e) holds the samples with (t - t_s) * B / (t_{e-1} - t_s) in [k, k + 1).
  auto spans_in_band = [&](std::size_t s, std::size_t e, double mean, double band) {
    const double t0 = time[s], span = (time[e - 1] - t0) / params.blocks;
    std::size_t begin = s;
    for (int k = 0; k < params.blocks; ++k) {
      std::size_t end = e;
      if (k + 1 < params.blocks) {
        end = static_cast<std::size_t>(std::lower_bound(time.begin() + static_cast<std::ptrdiff_t>(begin),
                                                        time.begin() + static_cast<std::ptrdiff_t>(e),
                                                        t0 + (k + 1) * span) -
                                       time.begin());
      }
      if (end == begin) return false;
      const double block_mean = (prefix[end] - prefix[begin]) / static_cast<double>(end - begin);
      if (std::abs(block_mean - mean) > band) return false;
      begin = end;
    }
    return true;
  };
  // Sliding window [s, e) with running sum and monotone deques for min/max.
  std::deque<std::size_t> lo, hi;
  double sum = 0;
  std::size_t e = 0;
  for (std::size_t s = 0; s < n; ++s) {
    const double t_end = time[s] + params.window;
    const double slack = 1e-9 * std::max(1.0, std::abs(t_end));  // sampling round-off
    while (e < n && time[e] <= t_end + slack) {
      const double v = kinetic_energy[e];
      sum += v;
      while (!lo.empty() && kinetic_energy[lo.back()] >= v) lo.pop_back();
      while (!hi.empty() && kinetic_energy[hi.back()] <= v) hi.pop_back();
      lo.push_back(e);
      hi.push_back(e);
      ++e;
    }
    if (e == n && time[n - 1] < t_end - slack) break;  // the window runs past the series
    const double mean = sum / static_cast<double>(e - s);
    const double band = params.tolerance * std::abs(mean);
    const bool steady = params.blocks == 1 ? kinetic_energy[hi.front()] - mean <= band &&
                                                 mean - kinetic_energy[lo.front()] <= band
                                           : spans_in_band(s, e, mean, band);
    if (steady) {
      return {true, s, time[s]};
    }
    sum -= kinetic_energy[s];
    if (lo.front() == s) lo.pop_front();
    if (hi.front() == s) hi.pop_front();
  }
  return {};
}

std::vector<std::size_t> select_instants(std::size_t first, std::size_t available, std::size_t n) {
  std::vector<std::size_t> out;
  if (n == 0 || n >= available) {
    for (std::size_t k = 0; k < available; ++k) out.push_back(first + k);
    return out;
  }
  if (n == 1) return {first + (available - 1) / 2};
  for (std::size_t k = 0; k < n; ++k) {
    const double x = static_cast<double>(k) * static_cast<double>(available - 1) / static_cast<double>(n - 1);
    out.push_back(first + static_cast<std::size_t>(std::llround(x)));
  }
  return out;
}

Truncation mser_truncation(const std::vector<double>& x, std::size_t batch) {
  Truncation t;
  if (batch == 0) throw std::invalid_argument("mser_truncation: batch must be >= 1");
  const std::size_t k = x.size() / batch;
  t.batches = k;
  if (k < 4) return t;
  std::vector<double> y(k);
  double shift = 0;  // centred: the tail variances below stay free of cancellation
  for (std::size_t j = 0; j < k; ++j) {
    double sum = 0;
    for (std::size_t i = 0; i < batch; ++i) sum += x[j * batch + i];
    y[j] = sum / static_cast<double>(batch);
    shift += y[j] / static_cast<double>(k);
  }
  for (double& v : y) v -= shift;
  // Tail sums from the end, so every d costs O(1): S1 = sum Y, S2 = sum Y^2.
  double s1 = 0, s2 = 0, best = std::numeric_limits<double>::infinity();
  std::size_t best_d = 0;
  std::vector<double> stat(k / 2 + 1);
  for (std::size_t j = k; j-- > 0;) {
    s1 += y[j];
    s2 += y[j] * y[j];
    if (j <= k / 2) {
      const double m = static_cast<double>(k - j);
      stat[j] = std::max(0.0, s2 - s1 * s1 / m) / (m * m);
    }
  }
  for (std::size_t d = 0; d <= k / 2; ++d) {
    if (stat[d] < best) {  // the earliest of equal minima
      best = stat[d];
      best_d = d;
    }
  }
  t.first = best_d * batch;
  t.at_limit = best_d == k / 2;
  return t;
}

}  // namespace powderflow::analysis
