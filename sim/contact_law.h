// Interface between the contact law (per-pair physics) and the engine (loops).
// The engine precomputes one PairLaw per species pair at set-up and calls
// evaluate_contact() for every touching pair; the law never sees particle
// arrays, the engine never sees formulas.
#pragma once

#include <Eigen/Core>

#include "io/scene.h"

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
  double damping_scale = 1;  // multiplier on the closed-form damping (calibration)
  double friction = 0.0;
  double cohesion = 0.0;     // SJKR energy density; 0 disables cohesion
  bool tangential_reduce = false;
};

// Geometry and kinematics of one contact, as seen from particle i.
struct ContactInput {
  double overlap = 0.0;  // r_i + r_j - |x_i - x_j| > 0
  double distance = 0.0; // |x_i - x_j|
  double r_i = 0.0, r_j = 0.0;
  double m_i = 0.0, m_j = 0.0;  // a fixed particle passes +inf (m_eff -> m_i)
  Vec3 n = Vec3::Zero();        // unit vector from j to i
  Vec3 v_rel = Vec3::Zero();    // velocity of i's surface relative to j's at the contact point
};

struct ContactOutput {
  Vec3 force = Vec3::Zero();       // total force on i (j gets minus this)
  Vec3 f_tangential = Vec3::Zero();// tangential part, for torques: t_i = -r_i n x F_t, t_j = -r_j n x F_t
  double f_normal = 0.0;           // signed normal magnitude along n (repulsive > 0)
};

// shear: the contact's tangential history (updated in place); dt: time step.
ContactOutput evaluate_contact(const PairLaw& law, const ContactInput& in, Vec3& shear, double dt);

// Build the law for species pair (a, b) from the scene's material table.
PairLaw make_pair_law(const io::Scene& scene, int a, int b);

}  // namespace powderflow::sim
