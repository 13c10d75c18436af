// Mindlin tangential spring with history and a Coulomb limit, in the two
// variants of the reference codes. xi is the contact's shear displacement
// (d_p), kept by the engine per contact and updated here in place.
#pragma once

#include <Eigen/Core>

namespace powderflow::sim::contact {

// LIGGGHTS `tangential history` (LG src/tangential_model_history.h; dem-anchors 1.4):
// xi += v_t dt; xi -= (xi.n) n (projection only, no rescaling);
// F_t = -k_t xi; if |F_t| > f_cap: scale F_t to f_cap, truncate xi = -F_t/k_t and
// add no damping; else F_t -= gamma_t v_t.
inline Eigen::Vector3d tangential_liggghts(Eigen::Vector3d& xi, const Eigen::Vector3d& n,
                                           const Eigen::Vector3d& v_t, double k_t, double gamma_t,
                                           double f_cap, double dt) {
  xi += v_t * dt;
  xi -= xi.dot(n) * n;
  Eigen::Vector3d f = -k_t * xi;
  const double f_spring = k_t * xi.norm();
  if (f_spring > f_cap) {
    f *= f_cap / f_spring;
    xi = -f / k_t;
    return f;
  }
  return f - gamma_t * v_t;
}

// LAMMPS `pair_style granular ... tangential mindlin` (LMP gran_sub_mod_tangential.cpp;
// dem-anchors 2.2): project xi onto the tangent plane and rescale it to its old
// magnitude (Luding 2008 eq. 17), add v_t dt, F_t = -k_t xi - gamma_t v_t; Coulomb
// on spring + damping; on slip xi = -(F_t + gamma_t v_t)/k_t (Luding eq. 20).
inline Eigen::Vector3d tangential_lammps(Eigen::Vector3d& xi, const Eigen::Vector3d& n,
                                         const Eigen::Vector3d& v_t, double k_t, double gamma_t, double f_cap,
                                         double dt) {
  const double old_norm = xi.norm();
  xi -= xi.dot(n) * n;
  const double new_norm = xi.norm();
  if (new_norm > 0.0) xi *= old_norm / new_norm;
  xi += v_t * dt;
  const Eigen::Vector3d f_damp = -gamma_t * v_t;
  Eigen::Vector3d f = -k_t * xi + f_damp;
  const double f_mag = f.norm();
  if (f_mag > f_cap) {
    f *= f_cap / f_mag;
    xi = -(f - f_damp) / k_t;
  }
  return f;
}

}  // namespace powderflow::sim::contact
