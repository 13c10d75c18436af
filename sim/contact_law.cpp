#include "sim/contact_law.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>

namespace powderflow::sim {

double effective_youngs_modulus(double youngs, double poisson) {
  return 1.0 / (2.0 * (1.0 - poisson * poisson) / youngs);
}

double effective_shear_modulus(double youngs, double poisson) {
  return 1.0 / (2.0 * 2.0 * (2.0 - poisson) * (1.0 + poisson) / youngs);
}

double restitution_beta(double restitution) {
  if (!(restitution > 0.0 && restitution <= 1.0)) {
    std::ostringstream msg;
    msg << "restitution must be in (0, 1], got " << restitution;
    throw std::invalid_argument(msg.str());
  }
  const double log_e = std::log(restitution);
  return log_e / std::sqrt(log_e * log_e + std::numbers::pi * std::numbers::pi);
}

SpeciesParticle mean_particle(const io::Scene& scene, int species) {
  const auto sphere_mass = [](double diameter, double density) {
    return density * std::numbers::pi / 6.0 * diameter * diameter * diameter;
  };
  switch (species) {
    case io::kBulk:
      return {0.5 * scene.bulk.diameter, sphere_mass(scene.bulk.diameter, scene.bulk.density)};
    case io::kLubricant:
      return {0.5 * scene.lubricant.diameter, sphere_mass(scene.lubricant.diameter, scene.lubricant.density)};
    case io::kBed:
      return {0.5 * scene.bed_diameter, std::numeric_limits<double>::infinity()};
    default:
      throw std::invalid_argument("unknown species code " + std::to_string(species));
  }
}

double hertz_stiffness_restitution(double eta) {
  // The dimensionless form of m* d'' = -sqrt(R* d)(k_n d + m* gamma_n d') with
  // d = L x, t = T s, L = (v^2 m*/(k_n sqrt(R*)))^{2/5}, T = L/v, and
  // eta = gamma_n sqrt(R*) v^{1/5} (k_n sqrt(R*)/m*)^{-3/5}.
  constexpr double kStep = 1e-3;    // the undamped contact lasts 3.2 units
  constexpr double kMaxTime = 1e3;  // an overdamped contact creeps out: treat as e = 0
  const auto accel = [eta](double x, double v) {
    const double root = std::sqrt(std::max(x, 0.0));
    return -root * (x + eta * v);
  };
  double x = 0.0, v = 1.0;
  for (double t = 0.0; t < kMaxTime; t += kStep) {
    const double k1x = v, k1v = accel(x, v);
    const double k2x = v + 0.5 * kStep * k1v, k2v = accel(x + 0.5 * kStep * k1x, v + 0.5 * kStep * k1v);
    const double k3x = v + 0.5 * kStep * k2v, k3v = accel(x + 0.5 * kStep * k2x, v + 0.5 * kStep * k2v);
    const double k4x = v + kStep * k3v, k4v = accel(x + kStep * k3x, v + kStep * k3v);
    const double x_next = x + kStep / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x);
    const double v_next = v + kStep / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (x_next <= 0.0) {
      const double frac = x / (x - x_next);  // linear crossing inside the step
      return -(v + frac * (v_next - v));
    }
    x = x_next;
    v = v_next;
  }
  return 0.0;
}

namespace {

// eta with hertz_stiffness_restitution(eta) = e, by bisection (e falls with eta).
double hertz_stiffness_eta(double restitution, const std::string& pair) {
  if (restitution >= 1.0) return 0.0;
  double lo = 0.0, hi = 1.0;
  while (hertz_stiffness_restitution(hi) > restitution) {
    hi *= 2.0;
    if (hi > 1e4) {
      throw std::invalid_argument("restitution of the " + pair +
                                  " pair is too low for the hertz-stiffness damping fit");
    }
  }
  for (int iter = 0; iter < 60; ++iter) {
    const double mid = 0.5 * (lo + hi);
    (hertz_stiffness_restitution(mid) > restitution ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument(what);
}

}  // namespace

PairLaw make_pair_law(const io::Scene& scene, int a, int b) {
  require(a >= 0 && a < io::kNumSpecies && b >= 0 && b < io::kNumSpecies,
          "species pair (" + std::to_string(a) + ", " + std::to_string(b) + ") out of range");
  const std::string pair = io::pair_name(std::min(a, b), std::max(a, b));
  const io::PairMaterial& mat = scene.material(std::min(a, b), std::max(a, b));
  require(scene.youngs_modulus > 0.0, "contact.youngs_modulus must be > 0");
  require(scene.poisson_ratio > -1.0 && scene.poisson_ratio <= 0.5,
          "contact.poisson_ratio must be in (-1, 0.5]");
  require(mat.friction >= 0.0, "friction of the " + pair + " pair must be >= 0");
  require(mat.cohesion >= 0.0, "cohesion of the " + pair + " pair must be >= 0");
  require(mat.rolling_friction >= 0.0, "rolling_friction of the " + pair + " pair must be >= 0");

  PairLaw law;
  law.normal = scene.normal_model;
  law.tangential = scene.tangential_model;
  law.cohesion_model = scene.cohesion_model;
  law.y_eff = effective_youngs_modulus(scene.youngs_modulus, scene.poisson_ratio);
  law.g_eff = effective_shear_modulus(scene.youngs_modulus, scene.poisson_ratio);
  try {
    law.beta = restitution_beta(mat.restitution);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("restitution of the " + pair + " pair: " + e.what());
  }
  law.restitution = mat.restitution;
  law.friction = mat.friction;
  law.cohesion = mat.cohesion;
  law.rolling_friction = mat.rolling_friction;
  law.cap_cohesion = scene.tangential_reduce ? 1.0 : 0.0;
  law.reference_velocity = scene.reference_velocity;

  if (law.normal == io::NormalModel::kHertzStiffness) {
    // gamma_n from the universal e(eta) at the pair's mean particles and v_ref;
    // gamma_t keeps hertz's ratio gamma_t/gamma_n = sqrt(S_t/S_n) = sqrt(4 G*/Y*).
    require(scene.reference_velocity > 0.0, "contact.reference_velocity must be > 0");
    const SpeciesParticle pa = mean_particle(scene, a), pb = mean_particle(scene, b);
    require(pa.radius > 0.0 && pb.radius > 0.0 && pa.mass > 0.0 && pb.mass > 0.0,
            "the " + pair + " pair needs positive diameters and densities for the hertz-stiffness fit");
    const double r_eff = 1.0 / (1.0 / pa.radius + 1.0 / pb.radius);
    const double m_eff = 1.0 / (1.0 / pa.mass + 1.0 / pb.mass);
    const double stiffness = (4.0 / 3.0) * law.y_eff * std::sqrt(r_eff) / m_eff;
    const double eta = hertz_stiffness_eta(mat.restitution, pair);
    law.gamma_n_stiffness =
        eta * std::pow(scene.reference_velocity, -0.2) * std::pow(stiffness, 0.6) / std::sqrt(r_eff);
    law.gamma_t_stiffness = law.gamma_n_stiffness * std::sqrt(4.0 * law.g_eff / law.y_eff);
  }
  return law;
}

}  // namespace powderflow::sim
