// Mindlin tangential spring with history and a Coulomb limit, in the two
// variants of the reference codes. xi is the contact's shear displacement
// (d_p), kept by the engine per contact and updated here in place.
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "sim/contact/hot_inline.h"

namespace powderflow::sim::contact {

// LIGGGHTS `tangential history` (LG src/tangential_model_history.h; dem-anchors 1.4):
// xi += v_t dt; xi -= (xi.n) n (projection only, no rescaling);
// F_t = -k_t xi; if |F_t| > f_cap: scale F_t to f_cap, truncate xi = -F_t/k_t and
// add no damping; else F_t -= gamma_t v_t.
// In components, branch-free (selects, not jumps): the engine evaluates
// contacts in SIMD lanes, and a lane that slips must not stop its neighbours
// from sticking. (sx, sy, sz) = xi, updated; n the unit normal; u = v_t;
// the force F_t is written to (fx, fy, fz).
POWDERFLOW_HOT_INLINE void tangential_liggghts(double& sx, double& sy, double& sz, double nx, double ny,
                                               double nz, double ux, double uy, double uz, double k_t,
                                               double gamma_t, double f_cap, double dt, double& fx,
                                               double& fy, double& fz) {
  sx += ux * dt;
  sy += uy * dt;
  sz += uz * dt;
  const double s_n = sx * nx + sy * ny + sz * nz;
  sx -= s_n * nx;
  sy -= s_n * ny;
  sz -= s_n * nz;
  const double ex = -k_t * sx, ey = -k_t * sy, ez = -k_t * sz;
  const double f_spring = k_t * std::sqrt(sx * sx + sy * sy + sz * sz);
  const bool slip = f_spring > f_cap;
  const double scale = f_cap / f_spring;  // used only when slipping (f_spring > 0 then)
  const double gx = ex * scale, gy = ey * scale, gz = ez * scale;
  fx = slip ? gx : ex - gamma_t * ux;
  fy = slip ? gy : ey - gamma_t * uy;
  fz = slip ? gz : ez - gamma_t * uz;
  const double inv_k = -1.0 / k_t;  // one division, not three
  sx = slip ? gx * inv_k : sx;
  sy = slip ? gy * inv_k : sy;
  sz = slip ? gz * inv_k : sz;
}

// LAMMPS `pair_style granular ... tangential mindlin` (LMP gran_sub_mod_tangential.cpp;
// dem-anchors 2.2): project xi onto the tangent plane and rescale it to its old
// magnitude (Luding 2008 eq. 17), add v_t dt, F_t = -k_t xi - gamma_t v_t; Coulomb
// on spring + damping; on slip xi = -(F_t + gamma_t v_t)/k_t (Luding eq. 20).
POWDERFLOW_HOT_INLINE void tangential_lammps(double& sx, double& sy, double& sz, double nx, double ny,
                                             double nz, double ux, double uy, double uz, double k_t,
                                             double gamma_t, double f_cap, double dt, double& fx, double& fy,
                                             double& fz) {
  const double old_norm = std::sqrt(sx * sx + sy * sy + sz * sz);
  const double s_n = sx * nx + sy * ny + sz * nz;
  sx -= s_n * nx;
  sy -= s_n * ny;
  sz -= s_n * nz;
  const double new_norm = std::sqrt(sx * sx + sy * sy + sz * sz);
  const double rescale = new_norm > 0.0 ? old_norm / new_norm : 1.0;
  sx = sx * rescale + ux * dt;
  sy = sy * rescale + uy * dt;
  sz = sz * rescale + uz * dt;
  const double dx = -gamma_t * ux, dy = -gamma_t * uy, dz = -gamma_t * uz;  // damping
  const double ex = -k_t * sx + dx, ey = -k_t * sy + dy, ez = -k_t * sz + dz;
  const double f_mag = std::sqrt(ex * ex + ey * ey + ez * ez);
  const bool slip = f_mag > f_cap;
  const double scale = f_cap / f_mag;
  const double gx = ex * scale, gy = ey * scale, gz = ez * scale;
  fx = slip ? gx : ex;
  fy = slip ? gy : ey;
  fz = slip ? gz : ez;
  const double inv_k = -1.0 / k_t;
  sx = slip ? (gx - dx) * inv_k : sx;
  sy = slip ? (gy - dy) * inv_k : sy;
  sz = slip ? (gz - dz) * inv_k : sz;
}

// The same two on Eigen vectors (walls, the collision driver, tests).
inline Eigen::Vector3d tangential_liggghts(Eigen::Vector3d& xi, const Eigen::Vector3d& n,
                                           const Eigen::Vector3d& v_t, double k_t, double gamma_t,
                                           double f_cap, double dt) {
  Eigen::Vector3d f;
  tangential_liggghts(xi[0], xi[1], xi[2], n[0], n[1], n[2], v_t[0], v_t[1], v_t[2], k_t, gamma_t, f_cap, dt,
                      f[0], f[1], f[2]);
  return f;
}

inline Eigen::Vector3d tangential_lammps(Eigen::Vector3d& xi, const Eigen::Vector3d& n,
                                         const Eigen::Vector3d& v_t, double k_t, double gamma_t, double f_cap,
                                         double dt) {
  Eigen::Vector3d f;
  tangential_lammps(xi[0], xi[1], xi[2], n[0], n[1], n[2], v_t[0], v_t[1], v_t[2], k_t, gamma_t, f_cap, dt,
                    f[0], f[1], f[2]);
  return f;
}

}  // namespace powderflow::sim::contact
