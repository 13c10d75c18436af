// Interface between the contact law (per-pair physics) and the engine (loops).
// The engine precomputes one PairLaw per species pair at set-up and calls
// evaluate_contact() for every touching pair; the law never sees particle
// arrays, the engine never sees formulas. The formulas live in the sub-model
// headers under sim/contact/ (each cites its source); docs/physics.md lists
// them with the defaults and the interpretation choices.
//
// evaluate_contact is inline (it runs once per contact per step). A loop that
// wants to dispatch on the models once, not per pair, can call
// evaluate_contact_as<normal, tangential>() directly.
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "io/scene.h"
#include "sim/contact/cohesion_sjkr.h"
#include "sim/contact/hot_inline.h"
#include "sim/contact/normal_hertz.h"
#include "sim/contact/rolling_cdt.h"
#include "sim/contact/tangential_history.h"

namespace powderflow::sim {

using Vec3 = Eigen::Vector3d;

// Parameters of one species pair, fixed for a run (units d_p, m_p, g, tau).
struct PairLaw {
  io::NormalModel normal = io::NormalModel::kHertz;
  io::TangentialModel tangential = io::TangentialModel::kLiggghts;
  io::CohesionModel cohesion_model = io::CohesionModel::kSjkr;
  double y_eff = 0.0;        // effective Young's modulus Y*
  double g_eff = 0.0;        // effective shear modulus G*
  double beta = 0.0;         // ln e / sqrt(ln^2 e + pi^2), <= 0
  double damping_scale = 1;  // multiplier on the closed-form normal damping (calibration)
  double friction = 0.0;
  double cohesion = 0.0;  // SJKR energy density; 0 disables cohesion
  double rolling_friction = 0.0;  // CDT mu_r; 0: no rolling torque (the engine then skips the model)
  // 1 with tangential_reduce (cohesion lowers the Coulomb limit), else 0; a
  // number, not a bool: the SIMD pair loop gathers it per lane.
  double cap_cohesion = 0.0;
  double restitution = 1.0;         // target normal restitution e of the pair
  double reference_velocity = 1.0;  // sqrt(g d_p): where hertz-stiffness damping is fitted
  // hertz-stiffness only: damping constants of the paper's eq. (1), 1/(tau d_p^{1/2})
  double gamma_n_stiffness = 0.0;
  double gamma_t_stiffness = 0.0;
};

// Geometry and kinematics of one contact, as seen from particle i.
// A plane (the bed backing wall) is body j with r_j = +inf and m_j = +inf:
// then R* = r_i, m* = m_i and the SJKR area is the plane's circle.
struct ContactInput {
  double overlap = 0.0;   // r_i + r_j - |x_i - x_j| > 0
  double distance = 0.0;  // |x_i - x_j| (informational: the law works from overlap)
  double r_i = 0.0, r_j = 0.0;
  double m_i = 0.0, m_j = 0.0;  // a fixed particle passes +inf (m_eff -> m_i)
  Vec3 n = Vec3::Zero();        // unit vector from j to i
  Vec3 v_rel = Vec3::Zero();    // velocity of i's surface relative to j's at the contact point
  Vec3 w_rel = Vec3::Zero();    // w_i - w_j (rolling friction only; a plane does not spin)
};

struct ContactOutput {
  Vec3 force = Vec3::Zero();         // total force on i (j gets minus this)
  Vec3 f_tangential = Vec3::Zero();  // tangential part, for torques: t_i = -r_i n x F_t, t_j = -r_j n x F_t
  double f_normal = 0.0;             // signed normal magnitude along n (repulsive > 0), cohesion included
  Vec3 torque_rolling = Vec3::Zero();  // rolling-friction torque on i (j gets minus this)
};

// One contact with the models fixed at compile time and the effective radius
// R* and mass m* given (the engine forms them from stored inverse radii and
// masses: 1/(1/r_i + 1/r_j), 1/(1/m_i + 1/m_j), the same values as below).
// Requires overlap > 0. The contact ends when the overlap returns to 0 (the
// engine then drops the history); F_n is not clamped, so it may turn slightly
// attractive (damping) just before that, as LIGGGHTS with limitForce off.
// In components and without branches: the engine's pair loop evaluates it in
// SIMD lanes. n: unit normal from j to i; v: v_rel; s: the shear history xi,
// updated; writes the force on i to f, its tangential part to f_t and the
// elastic normal force k_n delta to f_elastic (rolling friction's load);
// returns the signed normal magnitude (repulsive > 0, cohesion included).
template <io::NormalModel kNormal, io::TangentialModel kTangential>
POWDERFLOW_HOT_INLINE double contact_forces(const PairLaw& law, double overlap, double r_i, double r_j,
                                            double r_eff, double m_eff, double nx, double ny, double nz,
                                            double vx, double vy, double vz, double& sx, double& sy,
                                            double& sz, double dt, double& fx, double& fy, double& fz,
                                            double& ftx, double& fty, double& ftz, double& f_elastic) {
  contact::SpringDashpot c;
  if constexpr (kNormal == io::NormalModel::kHertz) {
    c = contact::hertz_coefficients({law.y_eff, law.g_eff, law.beta, law.damping_scale}, r_eff, m_eff,
                                    overlap);
  } else {
    c = contact::hertz_stiffness_coefficients(
        {(4.0 / 3.0) * law.y_eff, 8.0 * law.g_eff, law.gamma_n_stiffness, law.gamma_t_stiffness,
         law.damping_scale},
        r_eff, m_eff, overlap);
  }
  const double v_n = vx * nx + vy * ny + vz * nz;
  const double ux = vx - v_n * nx, uy = vy - v_n * ny, uz = vz - v_n * nz;  // v_t
  f_elastic = c.k_n * overlap;
  const double f_elastic_damped = f_elastic - c.gamma_n * v_n;

  const double area = law.cohesion_model == io::CohesionModel::kSjkr
                          ? contact::sjkr_area(overlap, r_i, r_j)
                          : contact::sjkr2_area(overlap, r_i, r_j, r_eff);
  const double f_cohesion = law.cohesion > 0.0 ? law.cohesion * area : 0.0;
  // Coulomb limit from |F_n| with damping, without cohesion unless tangential_reduce
  // (LIGGGHTS: Ft_friction = xmu * fabs(Fn)); x - 0 y is x exactly.
  const double f_cap = law.friction * std::abs(f_elastic_damped - law.cap_cohesion * f_cohesion);

  if constexpr (kTangential == io::TangentialModel::kLiggghts) {
    contact::tangential_liggghts(sx, sy, sz, nx, ny, nz, ux, uy, uz, c.k_t, c.gamma_t, f_cap, dt, ftx, fty,
                                 ftz);
  } else {
    contact::tangential_lammps(sx, sy, sz, nx, ny, nz, ux, uy, uz, c.k_t, c.gamma_t, f_cap, dt, ftx, fty,
                               ftz);
  }
  const double f_normal = f_elastic_damped - f_cohesion;
  fx = f_normal * nx + ftx;
  fy = f_normal * ny + fty;
  fz = f_normal * nz + ftz;
  return f_normal;
}

// The same on Eigen vectors, from a ContactInput.
template <io::NormalModel kNormal, io::TangentialModel kTangential>
inline ContactOutput evaluate_contact_reduced(const PairLaw& law, const ContactInput& in, double r_eff,
                                              double m_eff, Vec3& shear, double dt) {
  ContactOutput out;
  double f_elastic;
  out.f_normal = contact_forces<kNormal, kTangential>(
      law, in.overlap, in.r_i, in.r_j, r_eff, m_eff, in.n.x(), in.n.y(), in.n.z(), in.v_rel.x(), in.v_rel.y(),
      in.v_rel.z(), shear[0], shear[1], shear[2], dt, out.force[0], out.force[1], out.force[2],
      out.f_tangential[0], out.f_tangential[1], out.f_tangential[2], f_elastic);
  if (law.rolling_friction > 0.0) {
    contact::rolling_cdt(law.rolling_friction, f_elastic, r_eff, in.n.x(), in.n.y(), in.n.z(), in.w_rel.x(),
                         in.w_rel.y(), in.w_rel.z(), out.torque_rolling[0], out.torque_rolling[1],
                         out.torque_rolling[2]);
  }
  return out;
}

// One contact with the models fixed at compile time. Requires in.overlap > 0.
template <io::NormalModel kNormal, io::TangentialModel kTangential>
inline ContactOutput evaluate_contact_as(const PairLaw& law, const ContactInput& in, Vec3& shear, double dt) {
  // 1/(1/a + 1/b) keeps R* = r_i and m* = m_i for a partner at +inf.
  const double r_eff = 1.0 / (1.0 / in.r_i + 1.0 / in.r_j);
  const double m_eff = 1.0 / (1.0 / in.m_i + 1.0 / in.m_j);
  return evaluate_contact_reduced<kNormal, kTangential>(law, in, r_eff, m_eff, shear, dt);
}

// shear: the contact's tangential history (updated in place); dt: time step.
inline ContactOutput evaluate_contact(const PairLaw& law, const ContactInput& in, Vec3& shear, double dt) {
  using io::NormalModel;
  using io::TangentialModel;
  if (law.normal == NormalModel::kHertz) {
    return law.tangential == TangentialModel::kLiggghts
               ? evaluate_contact_as<NormalModel::kHertz, TangentialModel::kLiggghts>(law, in, shear, dt)
               : evaluate_contact_as<NormalModel::kHertz, TangentialModel::kLammps>(law, in, shear, dt);
  }
  return law.tangential == TangentialModel::kLiggghts
             ? evaluate_contact_as<NormalModel::kHertzStiffness, TangentialModel::kLiggghts>(law, in, shear,
                                                                                             dt)
             : evaluate_contact_as<NormalModel::kHertzStiffness, TangentialModel::kLammps>(law, in, shear,
                                                                                           dt);
}

// Build the law for species pair (a, b) from the scene's material table.
// Symmetric in (a, b). Throws std::invalid_argument naming the pair when the
// restitution is outside (0, 1] or friction/cohesion/moduli are invalid.
// damping_scale is 1: sim::calibrate_damping (sim/collision.h) tunes it to the run's dt.
PairLaw make_pair_law(const io::Scene& scene, int a, int b);

// Effective moduli of two bodies of one material (dem-anchors 1.1):
// Y* = 1/[2(1-nu^2)/Y], G* = 1/[2 * 2(2-nu)(1+nu)/Y].
double effective_youngs_modulus(double youngs, double poisson);
double effective_shear_modulus(double youngs, double poisson);

// beta = ln e / sqrt(ln^2 e + pi^2) (LG createBetaEff). Throws unless 0 < e <= 1.
double restitution_beta(double restitution);

// A species' mean particle as a contact sees it. The frozen bed has mass +inf.
struct SpeciesParticle {
  double radius = 0.0;  // d_p
  double mass = 0.0;    // m_p
};
SpeciesParticle mean_particle(const io::Scene& scene, int species);

// Restitution of the dimensionless hertz-stiffness impact x'' = -x^{3/2} - eta x^{1/2} x'
// (x(0) = 0, x'(0) = 1), integrated with RK4 until x returns to 0.
double hertz_stiffness_restitution(double eta);

}  // namespace powderflow::sim
