// Steady-state detection (paper, sec. 2): the flow is steady once the total
// kinetic energy stays within a relative band of its mean over a window of
// time. With blocks = 1 every sample must lie in the band (the paper's words);
// with blocks = B > 1 the window is cut into B equal spans and each span's
// mean must (the band then bounds drift, not sample noise: docs/physics.md,
// "Steady state"). Samples are kept for one window; the decision is recomputed
// from them, so a restored detector decides exactly like the original.
#pragma once

#include <deque>
#include <optional>
#include <string>
#include <utility>

namespace powderflow::sim {

class SteadyStateDetector {
 public:
  SteadyStateDetector(double window, double tolerance, int blocks = 1);

  // Adds the sample (time, kinetic energy). Returns true on the sample at which
  // steady state is first detected: the samples of the last `window` all lie
  // (or the B span means) within tolerance * mean of their mean. It then
  // began at the window's start.
  bool add(double time, double kinetic_energy);
  std::optional<double> start_time() const { return start_; }

  // Exact text form (hex floats) for checkpoints, and its inverse.
  std::string serialize() const;
  void deserialize(const std::string& text);

 private:
  double window_, tolerance_;
  int blocks_;
  std::deque<std::pair<double, double>> samples_;
  std::optional<double> start_;
};

}  // namespace powderflow::sim
