// Steady-state window and averaging instants (docs/analysis.md §Steady state).
//
// Paper criterion: the flow is steady once the total kinetic energy stays
// within +-tolerance of its mean. Here: the steady window starts at the first
// sample t_s such that every KE sample in [t_s, t_s + window] lies within
// tolerance * mean of that interval's mean (the interval must lie inside the
// series); the steady state then lasts to the end of the series. With
// blocks = B > 1 the interval is cut into B equal spans and each span's mean
// must lie in the band instead (the engine's run.steady_blocks, same rule).
#pragma once

#include <cstddef>
#include <vector>

namespace powderflow::analysis {

struct SteadyStateParams {
  double window = 5.0;      // tau
  double tolerance = 0.01;  // relative KE band
  int blocks = 5;           // 1: every sample in the band
};

struct SteadyState {
  bool found = false;
  std::size_t first = 0;  // index of the first steady sample
  double time = 0;        // its time, tau
};

// time must be non-decreasing and as long as kinetic_energy.
SteadyState detect_steady_state(const std::vector<double>& time, const std::vector<double>& kinetic_energy,
                                const SteadyStateParams& params);

// MSER-5 truncation of an initial transient (White, Simulation 69:323, 1997;
// Franklin & White 2008): the series is cut into batches of `batch` samples
// with means Y_1..Y_k, and the first d batches are dropped where
// sum_{j>d} (Y_j - mean_{j>d} Y)^2 / (k - d)^2 is least, d <= k/2. Unlike the
// kinetic-energy criterion it looks at the quantity averaged itself, so it
// catches a flow whose structure still relaxes after its energy is steady.
struct Truncation {
  std::size_t first = 0;  // first sample kept
  bool at_limit = false;  // the least statistic was at d = k/2: no stationary tail found
  std::size_t batches = 0;
};
Truncation mser_truncation(const std::vector<double>& x, std::size_t batch = 5);

// n indices spread uniformly over [first, first + available), rounded to the
// nearest sample; every index when n == 0 or n >= available.
std::vector<std::size_t> select_instants(std::size_t first, std::size_t available, std::size_t n);

}  // namespace powderflow::analysis
