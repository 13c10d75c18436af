// Numbers out of an analysis summary (summary.json): a mean with its standard
// error, or a single number; NaN where the summary has no such entry (an
// older analysis, or a quantity the case does not define).
#pragma once

#include <cmath>
#include <initializer_list>

#include "io/json.h"

namespace powderflow::apps::sweep {

struct Estimate {
  double mean = NAN, err = NAN;
  // Block averaging found no plateau: err is the largest standard error over
  // block sizes with >= 4 blocks and may still rise with the block size, so it
  // is a lower bound (analysis/averaging/block_average.h).
  bool no_plateau = false;
  double tau_int = NAN;      // integrated autocorrelation time, in the summary's time unit
  double independent = NAN;  // samples / (1 + 2 tau_int in samples): independent samples in the window
};

inline double number_at(const io::Json& j, std::initializer_list<const char*> path) {
  const io::Json* v = &j;
  for (const char* key : path) {
    v = v->find(key);
    if (!v) return NAN;
  }
  return v->is_number() ? v->as_number() : NAN;
}

// {mean, std_error} of the entry at `path`.
inline Estimate estimate(const io::Json& summary, std::initializer_list<const char*> path) {
  const io::Json* v = &summary;
  for (const char* key : path) {
    v = v->find(key);
    if (!v) return {};
  }
  Estimate e{number_at(*v, {"mean"}), number_at(*v, {"std_error"})};
  const io::Json* plateau = v->find("plateau");
  e.no_plateau = plateau && plateau->is_bool() && !plateau->as_bool();
  e.tau_int = number_at(*v, {"tau_int"});
  e.independent = number_at(*v, {"n"}) / (1 + 2 * number_at(*v, {"tau_int_samples"}));
  return e;
}

}  // namespace powderflow::apps::sweep
