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
  return {number_at(*v, {"mean"}), number_at(*v, {"std_error"})};
}

}  // namespace powderflow::apps::sweep
