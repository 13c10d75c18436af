#include "sim/steady_state.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "sim/state_text.h"

namespace powderflow::sim {

SteadyStateDetector::SteadyStateDetector(double window, double tolerance)
    : window_(window), tolerance_(tolerance) {
  if (!(window > 0.0) || !(tolerance > 0.0)) {
    throw std::invalid_argument(
        "steady-state detection needs run.steady_window > 0 and "
        "run.steady_tolerance > 0");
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
  const bool steady = std::all_of(samples_.begin(), samples_.end(), [&](const auto& s) {
    return std::abs(s.second - mean) <= tolerance_ * mean;
  });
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
