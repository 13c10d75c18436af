// Rolling friction, constant directional torque (LIGGGHTS `rolling_friction cdt`;
// LG src/rolling_model_cdt.h; dem-anchors 1.6). Not in the paper's model: a
// setting (rolling_friction.<pair>, default 0) for testing what resisting the
// lubricant's rolling does.
#pragma once

#include <algorithm>
#include <cmath>

#include "sim/contact/hot_inline.h"

namespace powderflow::sim::contact {

// Torque on i (j gets the opposite): -mu_r F_el R* w/|w|, w = w_i - w_j,
// F_el = k_n delta the elastic normal force, with the part along the normal n
// removed (no twisting resistance; LIGGGHTS removes it after scaling, so the
// magnitude is below mu_r F_el R* when w has a normal part). Branch-free for
// the SIMD pair loop: w = 0 gives zero through w/max(|w|, tiny).
POWDERFLOW_HOT_INLINE void rolling_cdt(double mu_r, double f_elastic, double r_eff, double nx, double ny,
                                       double nz, double wx, double wy, double wz, double& tx, double& ty,
                                       double& tz) {
  const double w = std::sqrt(wx * wx + wy * wy + wz * wz);
  const double s = mu_r * f_elastic * r_eff / std::max(w, 1e-300);
  const double ax = s * wx, ay = s * wy, az = s * wz;
  const double a_n = ax * nx + ay * ny + az * nz;
  tx = a_n * nx - ax;
  ty = a_n * ny - ay;
  tz = a_n * nz - az;
}

}  // namespace powderflow::sim::contact
