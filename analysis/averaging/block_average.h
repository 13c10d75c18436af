// Mean and standard error of a correlated series by block averaging
// (Flyvbjerg & Petersen, J. Chem. Phys. 91:461, 1989), streamed: memory grows
// with log2 of the series length (docs/analysis.md §Averaging).
//
// Level l holds the series averaged in blocks of 2^l samples. Its standard
// error SE_l = sqrt(var_l / n_l) rises with l and plateaus once blocks exceed
// the correlation time. The plateau level is the smallest l with
// 2^(3l) > 2 N (SE_l / SE_0)^4 (Lee, Kent, Foulkes et al., PRE 83:066706, 2011;
// the pyblock rule), among levels with at least 4 blocks; the reported SE is
// the largest SE_l up to that level. The statistical inefficiency g = (SE / SE_0)^2 = 1 + 2 tau_int
// gives the integrated autocorrelation time, in samples.
#pragma once

#include <cstdint>
#include <vector>

namespace powderflow::analysis {

struct BlockEstimate {
  double mean = 0;
  double std_error = 0;  // standard error of the mean (see below)
  double tau_int = 0;    // integrated autocorrelation time, samples (>= 0)
  std::int64_t n = 0;    // samples
  bool plateau = false;  // false: no level with >= 4 blocks met the rule; std_error
                         // is then the largest SE over those levels (possibly an underestimate)
  int level = 0;         // chosen level (block size 2^level)
};

struct BlockLevel {
  std::int64_t block_size = 0, n_blocks = 0;
  double std_error = 0, std_error_error = 0;  // SE and its own error SE / sqrt(2 (n - 1))
};

class BlockAverager {
 public:
  void add(double x);
  std::int64_t count() const { return levels_.empty() ? 0 : levels_[0].n; }
  std::vector<BlockLevel> levels() const;
  BlockEstimate estimate() const;

 private:
  struct Level {
    std::int64_t n = 0;
    double mean = 0, m2 = 0;  // Welford
    bool has_pending = false;
    double pending = 0;
  };
  std::vector<Level> levels_;
};

}  // namespace powderflow::analysis
