// Simplified JKR cohesion (LIGGGHTS `cohesion sjkr` / `sjkr2`;
// LG src/cohesion_model_sjkr.h, sjkr2.h; dem-anchors 1.5): an attractive normal
// force F = C A while the surfaces overlap, C the cohesion energy density
// (m_p g / d_p^2) and A a contact area (d_p^2).
#pragma once

#include <cmath>

#include "sim/contact/hot_inline.h"

namespace powderflow::sim::contact {

// sjkr: A = pi a^2, a the radius of the sphere-sphere intersection circle.
// LIGGGHTS writes it as -(pi/4)(d-R_i-R_j)(d+R_i-R_j)(d-R_i+R_j)(d+R_i+R_j)/d^2;
// with d = R_i + R_j - delta this is
//   A = (pi/4) delta (2R_i - delta)(2R_j - delta)(2R_i + 2R_j - delta) / d^2,
// the same value without the cancellation that ruins the first form at
// delta ~ 1e-6. A plane (r_j = +inf): A = pi (R_i^2 - (R_i - delta)^2) = pi delta (2R_i - delta).
// Selects, not branches (the engine's SIMD pair loop): the sphere form is NaN
// for a plane and is discarded there.
POWDERFLOW_HOT_INLINE double sjkr_area(double overlap, double r_i, double r_j) {
  constexpr double kPi = 3.14159265358979323846;
  const double plane = kPi * overlap * (2.0 * r_i - overlap);
  const double d = r_i + r_j - overlap;
  const double sphere = 0.25 * kPi * overlap * (2.0 * r_i - overlap) * (2.0 * r_j - overlap) *
                        (2.0 * (r_i + r_j) - overlap) / (d * d);
  return std::isinf(r_j) ? plane : sphere;
}

// sjkr2: A = 2 pi delta (2 R*) between spheres and 2 pi R_i delta against a
// plane, both as LIGGGHTS has them (the sphere form is twice the small-overlap
// lens area 2 pi R* delta, the plane form equals it).
// r_eff = R* = r_i r_j / (r_i + r_j), given: the engine has it already (a division fewer).
POWDERFLOW_HOT_INLINE double sjkr2_area(double overlap, double r_i, double r_j, double r_eff) {
  constexpr double kPi = 3.14159265358979323846;
  const double plane = 2.0 * kPi * r_i * overlap;
  return std::isinf(r_j) ? plane : 4.0 * kPi * overlap * r_eff;
}

inline double sjkr2_area(double overlap, double r_i, double r_j) {
  return sjkr2_area(overlap, r_i, r_j, r_i * r_j / (r_i + r_j));
}

}  // namespace powderflow::sim::contact
