// Steady-state detection (paper, sec. 2): the flow is steady once the total
// kinetic energy stays within a relative band of its running mean over a
// window of time. Samples are kept for one window; the decision is recomputed
// from them, so a restored detector decides exactly like the original.
#pragma once

#include <deque>
#include <optional>
#include <string>
#include <utility>

namespace powderflow::sim {

class SteadyStateDetector {
 public:
  SteadyStateDetector(double window, double tolerance);

  // Adds the sample (time, kinetic energy). Returns true on the sample at which
  // steady state is first detected: the samples of the last `window` all lie
  // within tolerance * mean of their mean. It then began at the window's start.
  bool add(double time, double kinetic_energy);
  std::optional<double> start_time() const { return start_; }

  // Exact text form (hex floats) for checkpoints, and its inverse.
  std::string serialize() const;
  void deserialize(const std::string& text);

 private:
  double window_, tolerance_;
  std::deque<std::pair<double, double>> samples_;
  std::optional<double> start_;
};

}  // namespace powderflow::sim
