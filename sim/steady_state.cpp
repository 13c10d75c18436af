#include "sim/steady_state.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "sim/state_text.h"

namespace powderflow::sim {

SteadyStateDetector::SteadyStateDetector(double window, double tolerance, int blocks)
    : window_(window), tolerance_(tolerance), blocks_(blocks) {
  if (!(window > 0.0) || !(tolerance > 0.0) || blocks < 1) {
    throw std::invalid_argument(
        "steady-state detection needs run.steady_window > 0, run.steady_tolerance > 0 and "
        "run.steady_blocks >= 1");
  }
}

bool SteadyStateDetector::add(double time, double kinetic_energy) {
  samples_.emplace_back(time, kinetic_energy);
  // Keep exactly one window: the oldest kept sample is the last one at least
  // `window` before the newest.
  while (samples_.size() > 2 && time - samples_[1].first >= window_) samples_.pop_front();
  if (start_ || time - samples_.front().first < window_) return false;
  double sum = 0.0;
  for (const auto& s : samples_) sum += s.second;
  const double mean = sum / static_cast<double>(samples_.size());
  const double band = tolerance_ * mean;
  bool steady = true;
  if (blocks_ == 1) {
    steady = std::all_of(samples_.begin(), samples_.end(),
                         [&](const auto& s) { return std::abs(s.second - mean) <= band; });
  } else {
    // Span k holds the samples with (t - t0) * B / (t_last - t0) in [k, k + 1).
    const double t0 = samples_.front().first, span = (samples_.back().first - t0) / blocks_;
    std::vector<double> block_sum(static_cast<std::size_t>(blocks_), 0.0);
    std::vector<std::size_t> block_count(block_sum.size(), 0);
    for (const auto& [t, ke] : samples_) {
      const auto k = std::min(static_cast<std::size_t>((t - t0) / span), block_sum.size() - 1);
      block_sum[k] += ke;
      ++block_count[k];
    }
    for (std::size_t k = 0; k < block_sum.size() && steady; ++k) {
      steady = block_count[k] > 0 && std::abs(block_sum[k] / static_cast<double>(block_count[k]) - mean) <= band;
    }
  }
  if (steady) start_ = samples_.front().first;
  return steady;
}

std::string SteadyStateDetector::serialize() const {
  std::ostringstream out;
  out << "steady_start " << (start_ ? hex_double(*start_) : std::string("none")) << "\n";
  out << "steady_samples " << samples_.size() << "\n";
  for (const auto& [t, ke] : samples_) out << hex_double(t) << " " << hex_double(ke) << "\n";
  return out.str();
}

void SteadyStateDetector::deserialize(const std::string& text) {
  std::istringstream in(text);
  std::string key, value;
  std::size_t count = 0;
  if (!(in >> key >> value) || key != "steady_start") {
    throw std::runtime_error("checkpoint: steady-state detector state is malformed");
  }
  start_.reset();
  if (value != "none") start_ = parse_hex_double(value);
  if (!(in >> key >> count) || key != "steady_samples") {
    throw std::runtime_error("checkpoint: steady-state sample count is missing");
  }
  samples_.clear();
  for (std::size_t k = 0; k < count; ++k) {
    std::string t, ke;
    if (!(in >> t >> ke)) throw std::runtime_error("checkpoint: steady-state samples are truncated");
    samples_.emplace_back(parse_hex_double(t), parse_hex_double(ke));
  }
}

}  // namespace powderflow::sim
