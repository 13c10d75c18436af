// The seed paper's scene (Table 1, docs/physics.md) built directly, so the
// sim tests do not depend on the scene parser.
#pragma once

#include <numbers>

#include "io/scene.h"

namespace powderflow::test {

inline io::Scene seed_scene(io::HeavinessReading reading = io::HeavinessReading::kDensity) {
  io::Scene s;
  s.bulk.diameter = 1.0;
  s.bulk.polydispersity = 0.15;
  s.bulk.density = 6.0 / std::numbers::pi;  // a d_p sphere weighs m_p
  s.bulk.count = 180;
  s.lubricant.diameter = 0.1;
  s.heaviness = 2.4;
  s.heaviness_of = reading;
  s.lubricant.density =
      reading == io::HeavinessReading::kDensity ? s.bulk.density / 2.4 : s.bulk.density / (2.4 * 1e-3);
  s.number_ratio = 100;
  s.lubricant.count = 18000;
  s.bed_diameter = 1.0;
  s.youngs_modulus = 9.25e6;
  s.poisson_ratio = 0.3;
  const auto set = [&s](int a, int b, double mu, double e, double c) {
    s.pair[a][b] = s.pair[b][a] = io::PairMaterial{mu, e, c};
  };
  set(io::kBulk, io::kBulk, 0.3, 0.7, 0.0);
  set(io::kBulk, io::kLubricant, 0.1, 0.3, 8e4);
  set(io::kLubricant, io::kLubricant, 0.01, 0.051, 0.0);
  set(io::kBulk, io::kBed, 0.2, 0.7, 0.0);
  set(io::kLubricant, io::kBed, 0.1, 0.3, 8e4);
  set(io::kBed, io::kBed, 0.0, 1.0, 0.0);  // frozen: never in contact
  return s;
}

}  // namespace powderflow::test
