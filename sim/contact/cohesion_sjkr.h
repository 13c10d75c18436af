// Simplified JKR cohesion (LIGGGHTS `cohesion sjkr` / `sjkr2`;
// LG src/cohesion_model_sjkr.h, sjkr2.h; dem-anchors 1.5): an attractive normal
// force F = C A while the surfaces overlap, C the cohesion energy density
// (m_p g / d_p^2) and A a contact area (d_p^2).
#pragma once

#include <cmath>

namespace powderflow::sim::contact {

// sjkr: A = pi a^2, a the radius of the sphere-sphere intersection circle.
// LIGGGHTS writes it as -(pi/4)(d-R_i-R_j)(d+R_i-R_j)(d-R_i+R_j)(d+R_i+R_j)/d^2;
// with d = R_i + R_j - delta this is
//   A = (pi/4) delta (2R_i - delta)(2R_j - delta)(2R_i + 2R_j - delta) / d^2,
// the same value without the cancellation that ruins the first form at
// delta ~ 1e-6. A plane (r_j = +inf): A = pi (R_i^2 - (R_i - delta)^2) = pi delta (2R_i - delta).
inline double sjkr_area(double overlap, double r_i, double r_j) {
  constexpr double kPi = 3.14159265358979323846;
  if (std::isinf(r_j)) return kPi * overlap * (2.0 * r_i - overlap);
  const double d = r_i + r_j - overlap;
  return 0.25 * kPi * overlap * (2.0 * r_i - overlap) * (2.0 * r_j - overlap) *
         (2.0 * (r_i + r_j) - overlap) / (d * d);
}

// sjkr2: A = 2 pi delta (2 R*) between spheres and 2 pi R_i delta against a
// plane, both as LIGGGHTS has them (the sphere form is twice the small-overlap
// lens area 2 pi R* delta, the plane form equals it).
inline double sjkr2_area(double overlap, double r_i, double r_j) {
  constexpr double kPi = 3.14159265358979323846;
  if (std::isinf(r_j)) return 2.0 * kPi * r_i * overlap;
  const double r_eff = r_i * r_j / (r_i + r_j);
  return 4.0 * kPi * overlap * r_eff;
}

}  // namespace powderflow::sim::contact
