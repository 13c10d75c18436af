#include "analysis/averaging/block_average.h"

#include <algorithm>
#include <cmath>

namespace powderflow::analysis {

void BlockAverager::add(double x) {
  for (std::size_t l = 0;; ++l) {
    if (l == levels_.size()) levels_.emplace_back();
    Level& level = levels_[l];
    ++level.n;
    const double delta = x - level.mean;
    level.mean += delta / static_cast<double>(level.n);
    level.m2 += delta * (x - level.mean);
    if (!level.has_pending) {
      level.has_pending = true;
      level.pending = x;
      return;
    }
    level.has_pending = false;
    x = 0.5 * (level.pending + x);
  }
}

std::vector<BlockLevel> BlockAverager::levels() const {
  std::vector<BlockLevel> out;
  for (std::size_t l = 0; l < levels_.size(); ++l) {
    const Level& level = levels_[l];
    if (level.n < 2) break;
    const double n = static_cast<double>(level.n);
    BlockLevel b;
    b.block_size = std::int64_t{1} << l;
    b.n_blocks = level.n;
    b.std_error = std::sqrt(level.m2 / (n * (n - 1)));
    b.std_error_error = b.std_error / std::sqrt(2 * (n - 1));
    out.push_back(b);
  }
  return out;
}

BlockEstimate BlockAverager::estimate() const {
  BlockEstimate e;
  e.n = count();
  if (e.n == 0) return e;
  e.mean = levels_[0].mean;
  const auto levels = this->levels();
  if (levels.empty()) return e;  // one sample: no error estimate
  const double se0 = levels[0].std_error;
  if (!(se0 > 0)) {
    e.plateau = true;
    return e;
  }
  // Levels with fewer than 4 blocks give no usable SE; the reported SE is
  // the largest up to the chosen level (never below SE_0: conservative when
  // the series is anti-correlated and pairs of blocks happen to agree).
  const double n = static_cast<double>(e.n);
  double largest = 0;
  for (std::size_t l = 0; l < levels.size() && levels[l].n_blocks >= 4; ++l) {
    largest = std::max(largest, levels[l].std_error);
    e.std_error = largest;
    e.level = static_cast<int>(l);
    const double ratio = levels[l].std_error / se0;
    if (std::pow(static_cast<double>(levels[l].block_size), 3) > 2 * n * std::pow(ratio, 4)) {
      e.plateau = true;
      break;
    }
  }
  if (e.std_error == 0) e.std_error = se0;  // fewer than 4 samples
  e.tau_int = std::max(0.0, 0.5 * (std::pow(e.std_error / se0, 2) - 1));
  return e;
}

}  // namespace powderflow::analysis
