// Normal (and tangential-stiffness) coefficients of a Hertz contact, in the two
// damping forms powderflow offers. Both give the elastic force
// (4/3) Y* sqrt(R*) delta^{3/2}; they differ in how damping scales with overlap.
// Units: d_p, m_p, g, tau.
#pragma once

#include <cmath>

#include "sim/contact/hot_inline.h"

namespace powderflow::sim::contact {

// F_n = k_n delta - gamma_n v_n and F_t = -k_t xi - gamma_t v_t (v_n < 0 approaching).
struct SpringDashpot {
  double k_n = 0.0;      // m_p g / d_p^2 (per unit overlap)
  double gamma_n = 0.0;  // m_p / tau
  double k_t = 0.0;      // m_p g / d_p^2
  double gamma_t = 0.0;  // m_p / tau
};

// LIGGGHTS `model hertz` (LG src/normal_model_hertz.h; dem-anchors 1.2):
//   S_n = 2 Y* sqrt(R* delta), S_t = 8 G* sqrt(R* delta)
//   k_n = (4/3) Y* sqrt(R* delta), k_t = S_t
//   gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*), gamma_t = -2 sqrt(5/6) beta sqrt(S_t m*)
// The damping grows as delta^{1/4}, so restitution does not depend on impact speed.
struct HertzParams {
  double y_eff = 0.0;          // Y*, m_p g / d_p^2
  double g_eff = 0.0;          // G*, m_p g / d_p^2
  double beta = 0.0;           // ln e / sqrt(ln^2 e + pi^2), <= 0
  double damping_scale = 1.0;  // multiplier on gamma_n only (restitution calibration)
};

POWDERFLOW_HOT_INLINE SpringDashpot hertz_coefficients(const HertzParams& p, double r_eff, double m_eff,
                                                       double overlap) {
  constexpr double kTwoSqrtFiveSixths = 1.8257418583505538;  // 2 sqrt(5/6)
  const double sqrt_rd = std::sqrt(r_eff * overlap);
  const double s_n = 2.0 * p.y_eff * sqrt_rd;
  const double s_t = 8.0 * p.g_eff * sqrt_rd;
  SpringDashpot c;
  c.k_n = (4.0 / 3.0) * p.y_eff * sqrt_rd;
  c.k_t = s_t;
  c.gamma_n = -kTwoSqrtFiveSixths * p.beta * std::sqrt(s_n * m_eff) * p.damping_scale;
  c.gamma_t = -kTwoSqrtFiveSixths * p.beta * std::sqrt(s_t * m_eff);
  return c;
}

// The seed paper's eq. (1), LIGGGHTS `model hertz/stiffness`
// (LG src/normal_model_hertz_stiffness.h; dem-anchors 1.3):
//   F_n = sqrt(R* delta) (k_n delta - m* gamma_n v_n),  F_t = -sqrt(R* delta) (k_t xi + m* gamma_t v_t)
// with per-pair constants k_n, k_t, gamma_n, gamma_t. The damping grows as
// delta^{1/2}, so restitution depends on impact speed (e ~ f(gamma_n v^{1/5})).
struct HertzStiffnessParams {
  double k_n = 0.0;            // m_p g / d_p^{5/2}; powderflow uses (4/3) Y*
  double k_t = 0.0;            // m_p g / d_p^{5/2}; powderflow uses 8 G*
  double gamma_n = 0.0;        // 1 / (tau d_p^{1/2})
  double gamma_t = 0.0;        // 1 / (tau d_p^{1/2})
  double damping_scale = 1.0;  // multiplier on gamma_n only
};

POWDERFLOW_HOT_INLINE SpringDashpot hertz_stiffness_coefficients(const HertzStiffnessParams& p, double r_eff,
                                                                 double m_eff, double overlap) {
  const double sqrt_rd = std::sqrt(r_eff * overlap);
  SpringDashpot c;
  c.k_n = p.k_n * sqrt_rd;
  c.k_t = p.k_t * sqrt_rd;
  c.gamma_n = p.gamma_n * p.damping_scale * m_eff * sqrt_rd;
  c.gamma_t = p.gamma_t * m_eff * sqrt_rd;
  return c;
}

}  // namespace powderflow::sim::contact
