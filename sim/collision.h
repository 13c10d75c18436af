// A two-body contact integrator: sphere on sphere (either may be fixed) or
// sphere on a plane, advanced with the engine's velocity-Verlet scheme:
//   v(t+dt/2) = v(t) + dt/2 F(t)/m,        w(t+dt/2) = w(t) + dt/2 T(t)/I
//   x(t+dt)   = x(t) + dt v(t+dt/2)
//   F(t+dt), T(t+dt) = contact law at x(t+dt) with v(t+dt/2), w(t+dt/2)
//                      (the shear history advances by v_t(t+dt/2) dt)
//   v(t+dt)   = v(t+dt/2) + dt/2 F(t+dt)/m, w likewise
// with I = (2/5) m r^2. Used to calibrate the normal damping at start-up and by
// the verification tests (binary impacts, oblique impacts, incline, cohesion).
#pragma once

#include <Eigen/Geometry>
#include <optional>

#include "sim/contact_law.h"

namespace powderflow::sim {

struct Body {
  Vec3 x = Vec3::Zero();
  Vec3 v = Vec3::Zero();
  Vec3 omega = Vec3::Zero();
  double radius = 0.5;
  double mass = 1.0;  // +inf: fixed (never moves, feels no force)
};

// A fixed plane through point with unit normal pointing towards the sphere.
struct Plane {
  Vec3 point = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();
};

class TwoBodySystem {
 public:
  TwoBodySystem(const PairLaw& law, const Body& a, const Body& b, double dt,
                const Vec3& gravity = Vec3::Zero());
  TwoBodySystem(const PairLaw& law, const Body& a, const Plane& wall, double dt,
                const Vec3& gravity = Vec3::Zero());

  void step();

  const Body& a() const { return a_; }
  const Body& b() const { return b_; }
  double time() const { return time_; }
  double overlap() const { return overlap_; }  // <= 0 when apart
  bool touching() const { return overlap_ > 0.0; }
  const ContactOutput& contact() const { return contact_; }  // zero when apart
  const Vec3& shear() const { return shear_; }
  const Vec3& normal() const { return n_; }  // unit, from b (or the plane) to a

 private:
  void compute_forces();

  PairLaw law_;
  Body a_, b_;
  std::optional<Plane> wall_;
  double dt_;
  Vec3 gravity_;
  double time_ = 0.0;
  double overlap_ = 0.0;
  Vec3 n_ = Vec3::UnitZ();
  Vec3 shear_ = Vec3::Zero();
  ContactOutput contact_;
  Vec3 force_a_ = Vec3::Zero(), torque_a_ = Vec3::Zero();
  Vec3 force_b_ = Vec3::Zero(), torque_b_ = Vec3::Zero();
};

// One head-on collision at relative speed `speed`, from first touch to separation.
struct ImpactResult {
  double restitution = 0.0;   // separation / approach normal relative speed
  double contact_time = 0.0;  // tau; separation time interpolated linearly inside the last step
  double max_overlap = 0.0;   // d_p
  double max_force = 0.0;     // largest normal force, m_p g
  long steps_in_contact = 0;
};

// r_j = +inf: a plane; m_j = +inf: a fixed sphere (or the plane). Throws
// std::runtime_error if the bodies do not separate within 10^7 steps.
ImpactResult normal_impact(const PairLaw& law, double r_i, double r_j, double m_i, double m_j, double speed,
                           double dt);

struct Calibration {
  double speed = 0.0;               // impact speed the calibration used, sqrt(g d_p)
  double restitution_before = 0.0;  // measured with damping_scale = 1
  double restitution_after = 0.0;   // measured with the calibrated scale
  double damping_scale = 1.0;
};

// Impact speed of the hertz calibration: the geometric middle of the relative
// speeds 0.01-1 sqrt(g d_p) the restitution is verified over (the discrete error
// grows with speed, as 1/steps per contact ~ v^{1/5}).
inline constexpr double kHertzCalibrationSpeed = 0.1;

// Sets law.damping_scale so that normal_impact at the run's dt reproduces
// law.restitution (bisection on the scale to 1e-9), at kHertzCalibrationSpeed
// for hertz and at law.reference_velocity for hertz-stiffness (whose e is
// defined there only). Cohesion is switched off for the calibration impacts (e
// is the dashpot's). Leaves elastic pairs (e = 1) at scale 1. Throws
// std::runtime_error when no scale in [0.01, 100] reaches e (dt far too large).
Calibration calibrate_damping(PairLaw& law, double r_i, double r_j, double m_i, double m_j, double dt);

}  // namespace powderflow::sim
