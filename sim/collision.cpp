#include "sim/collision.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace powderflow::sim {

namespace {

double inverse(double mass) { return std::isinf(mass) ? 0.0 : 1.0 / mass; }
double inverse_inertia(const Body& b) {
  return std::isinf(b.mass) ? 0.0 : 1.0 / (0.4 * b.mass * b.radius * b.radius);
}

}  // namespace

TwoBodySystem::TwoBodySystem(const PairLaw& law, const Body& a, const Body& b, double dt, const Vec3& gravity)
    : law_(law), a_(a), b_(b), dt_(dt), gravity_(gravity) {
  compute_forces();
}

TwoBodySystem::TwoBodySystem(const PairLaw& law, const Body& a, const Plane& wall, double dt,
                             const Vec3& gravity)
    : law_(law), a_(a), wall_(wall), dt_(dt), gravity_(gravity) {
  b_.radius = std::numeric_limits<double>::infinity();
  b_.mass = std::numeric_limits<double>::infinity();
  compute_forces();
}

void TwoBodySystem::compute_forces() {
  ContactInput in;
  in.r_i = a_.radius;
  in.r_j = b_.radius;
  in.m_i = a_.mass;
  in.m_j = b_.mass;
  if (wall_) {
    n_ = wall_->normal;
    const double height = (a_.x - wall_->point).dot(n_);
    overlap_ = a_.radius - height;
    in.distance = height;
    in.v_rel = a_.v - a_.radius * a_.omega.cross(n_);
    in.w_rel = a_.omega;
  } else {
    const Vec3 d = a_.x - b_.x;
    const double dist = d.norm();
    n_ = d / dist;
    overlap_ = a_.radius + b_.radius - dist;
    in.distance = dist;
    in.v_rel = a_.v - b_.v - (a_.radius * a_.omega + b_.radius * b_.omega).cross(n_);
    in.w_rel = a_.omega - b_.omega;
  }
  force_a_ = std::isinf(a_.mass) ? Vec3::Zero() : Vec3(a_.mass * gravity_);
  force_b_ = std::isinf(b_.mass) ? Vec3::Zero() : Vec3(b_.mass * gravity_);
  torque_a_.setZero();
  torque_b_.setZero();
  if (overlap_ <= 0.0) {
    shear_.setZero();  // the contact ended: its history goes with it
    contact_ = ContactOutput{};
    return;
  }
  in.overlap = overlap_;
  in.n = n_;
  contact_ = evaluate_contact(law_, in, shear_, dt_);
  force_a_ += contact_.force;
  force_b_ -= contact_.force;
  const Vec3 n_cross_ft = n_.cross(contact_.f_tangential);
  torque_a_ = -a_.radius * n_cross_ft + contact_.torque_rolling;
  if (!wall_) torque_b_ = -b_.radius * n_cross_ft - contact_.torque_rolling;
}

void TwoBodySystem::step() {
  const double half = 0.5 * dt_;
  const double inv_m_a = inverse(a_.mass), inv_m_b = inverse(b_.mass);
  const double inv_i_a = inverse_inertia(a_), inv_i_b = wall_ ? 0.0 : inverse_inertia(b_);
  a_.v += half * inv_m_a * force_a_;
  a_.omega += half * inv_i_a * torque_a_;
  b_.v += half * inv_m_b * force_b_;
  b_.omega += half * inv_i_b * torque_b_;
  a_.x += dt_ * a_.v;
  b_.x += dt_ * b_.v;
  compute_forces();
  a_.v += half * inv_m_a * force_a_;
  a_.omega += half * inv_i_a * torque_a_;
  b_.v += half * inv_m_b * force_b_;
  b_.omega += half * inv_i_b * torque_b_;
  time_ += dt_;
}

ImpactResult normal_impact(const PairLaw& law, double r_i, double r_j, double m_i, double m_j, double speed,
                           double dt) {
  constexpr long kMaxSteps = 10'000'000;
  // Start at first touch (overlap exactly 0) in the centre-of-mass frame.
  Body a;
  a.radius = r_i;
  a.mass = m_i;
  a.v = Vec3(0, 0, -speed / (m_i / m_j + 1.0));
  const bool plane = std::isinf(r_j);
  Body b;
  if (!plane) {
    b.radius = r_j;
    b.mass = m_j;
    b.v = Vec3(0, 0, speed / (m_j / m_i + 1.0));
    a.x = Vec3(0, 0, r_i + r_j);
  } else {
    a.x = Vec3(0, 0, r_i);
  }
  TwoBodySystem sys = plane ? TwoBodySystem(law, a, Plane{}, dt) : TwoBodySystem(law, a, b, dt);

  ImpactResult result;
  double last_overlap = 0.0;
  for (long k = 0; k < kMaxSteps; ++k) {
    sys.step();
    if (!sys.touching()) {
      if (result.steps_in_contact == 0) throw std::runtime_error("normal_impact: the bodies never touched");
      result.contact_time = sys.time() - dt + dt * last_overlap / (last_overlap - sys.overlap());
      result.restitution = (sys.a().v - sys.b().v).dot(sys.normal()) / speed;
      return result;
    }
    ++result.steps_in_contact;
    last_overlap = sys.overlap();
    result.max_overlap = std::max(result.max_overlap, sys.overlap());
    result.max_force = std::max(result.max_force, sys.contact().f_normal);
  }
  throw std::runtime_error(
      "normal_impact: no separation within 1e7 steps (dt too small or contact overdamped)");
}

Calibration calibrate_damping(PairLaw& law, double r_i, double r_j, double m_i, double m_j, double dt) {
  Calibration cal;
  cal.speed = law.normal == io::NormalModel::kHertz ? kHertzCalibrationSpeed : law.reference_velocity;
  // The target e belongs to the dashpot: calibrate without the SJKR pull, which
  // would keep a slow cohesive pair together.
  PairLaw trial = law;
  trial.cohesion = 0.0;
  const auto measured = [&](double scale) {
    trial.damping_scale = scale;
    return normal_impact(trial, r_i, r_j, m_i, m_j, cal.speed, dt).restitution;
  };
  cal.restitution_before = measured(1.0);
  cal.restitution_after = cal.restitution_before;
  law.damping_scale = 1.0;
  if (law.restitution >= 1.0) return cal;

  const auto unreachable = [&] {
    std::ostringstream msg;
    msg << "calibrate_damping: restitution " << law.restitution << " is not reachable at dt = " << dt
        << " (closed form gives " << cal.restitution_before << "); the time step is too large for this pair";
    return std::runtime_error(msg.str());
  };
  // e falls as the scale grows: bracket the target, then bisect.
  double lo = 1.0, hi = 1.0;
  if (cal.restitution_before > law.restitution) {
    while (measured(hi) > law.restitution) {
      lo = hi;
      hi *= 1.5;
      if (hi > 100.0) throw unreachable();
    }
  } else {
    while (measured(lo) < law.restitution) {
      hi = lo;
      lo /= 1.5;
      if (lo < 1e-2) throw unreachable();
    }
  }
  for (int iter = 0; iter < 60 && (hi - lo) > 1e-9 * hi; ++iter) {
    const double mid = 0.5 * (lo + hi);
    (measured(mid) > law.restitution ? lo : hi) = mid;
  }
  law.damping_scale = 0.5 * (lo + hi);
  cal.damping_scale = law.damping_scale;
  cal.restitution_after = measured(law.damping_scale);
  return cal;
}

}  // namespace powderflow::sim
