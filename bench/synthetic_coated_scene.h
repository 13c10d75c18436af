// The N_r = 300 scene size for the analysis benchmarks: a 5 x 5 simple-cubic
// bed, 180 bulk spheres (d uniform in [0.85, 1.15]) on a jittered lattice up
// to z ~ 12 (a dilated flowing layer), and 300 lubricant spheres (d = 0.1) per
// bulk sphere attached by random sequential adsorption (overlap 1e-2 r with
// the bulk sphere, lubricant-lubricant centres >= 1.9 r apart, so some caps
// overlap); the lubricant that finds no room is placed at random outside the
// bulk spheres (free). Velocities: a linear shear profile
// plus noise. Deterministic for a seed.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

#include "io/frame.h"

namespace powderflow::bench {

inline io::Frame synthetic_coated_scene(std::uint64_t seed, int n_bulk = 180, int per_bulk = 300) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> g;
  io::Frame f;
  f.box.lo = {0, 0, 0};
  f.box.hi = {5, 5, 13};
  f.box.periodic = {true, true, false};
  auto& p = f.particles;
  const auto add = [&](int species, double r, double x, double y, double z, double density) {
    const std::size_t k = p.size();
    p.resize(k + 1);
    p.id[k] = static_cast<std::int64_t>(k) + 1;
    p.species[k] = species;
    p.radius[k] = r;
    p.mass[k] = density * 4.0 / 3.0 * M_PI * r * r * r;
    p.x[k] = x;
    p.y[k] = y;
    p.z[k] = z;
    const bool moving = species != io::kBed;
    p.vx[k] = moving ? 0.3 * z + 0.1 * g(rng) : 0;
    p.vy[k] = moving ? 0.1 * g(rng) : 0;
    p.vz[k] = moving ? 0.1 * g(rng) : 0;
    p.wx[k] = p.wy[k] = p.wz[k] = 0;
  };
  const double rho = 6 / M_PI;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) add(io::kBed, 0.5, i + 0.5, j + 0.5, 0.5, rho);
  // Bulk on a jittered body-centred lattice: 4 x 4 sites per layer (pitch
  // 1.25), alternate layers shifted by half a pitch, 0.9 apart: no overlaps.
  std::vector<std::size_t> bulk;
  for (int layer = 0; static_cast<int>(bulk.size()) < n_bulk; ++layer) {
    const double shift = layer % 2 == 0 ? 0.0 : 0.625;
    for (int i = 0; i < 4 && static_cast<int>(bulk.size()) < n_bulk; ++i) {
      for (int j = 0; j < 4 && static_cast<int>(bulk.size()) < n_bulk; ++j) {
        const double r = 0.5 * (0.85 + 0.3 * u(rng));
        bulk.push_back(p.size());
        add(io::kBulk, r, 0.3125 + 1.25 * i + shift + 0.02 * g(rng),
            0.3125 + 1.25 * j + shift + 0.02 * g(rng), 1.75 + 0.9 * layer + 0.02 * g(rng), rho);
      }
    }
  }
  const double r_l = 0.05;
  int unplaced = 0;
  for (const auto b : bulk) {
    const double D = p.radius[b] + r_l * (1 - 1e-2);
    std::vector<std::array<double, 3>> on_sphere;
    for (int k = 0; k < per_bulk; ++k) {
      bool placed = false;
      for (int attempt = 0; attempt < 30 && !placed; ++attempt) {
        const double nx = g(rng), ny = g(rng), nz = g(rng), n = std::sqrt(nx * nx + ny * ny + nz * nz);
        const std::array<double, 3> c = {p.x[b] + D * nx / n, p.y[b] + D * ny / n, p.z[b] + D * nz / n};
        placed = true;
        for (const auto& o : on_sphere) {
          const double dx = c[0] - o[0], dy = c[1] - o[1], dz = c[2] - o[2];
          if (dx * dx + dy * dy + dz * dz < 1.9 * 1.9 * r_l * r_l) {
            placed = false;
            break;
          }
        }
        if (placed) {
          on_sphere.push_back(c);
          add(io::kLubricant, r_l, c[0], c[1], c[2], rho / 2.4);
        }
      }
      if (!placed) ++unplaced;
    }
  }
  while (unplaced > 0) {
    const double x = 5 * u(rng), y = 5 * u(rng), z = 1.05 + 11 * u(rng);
    bool free = true;
    for (const auto b : bulk) {
      double dx = x - p.x[b], dy = y - p.y[b];
      dx -= 5 * std::nearbyint(dx / 5);
      dy -= 5 * std::nearbyint(dy / 5);
      const double dz = z - p.z[b], s = p.radius[b] + r_l;
      if (dx * dx + dy * dy + dz * dz < s * s) {
        free = false;
        break;
      }
    }
    if (!free) continue;
    add(io::kLubricant, r_l, x, y, z, rho / 2.4);
    --unplaced;
  }
  return f;
}

// Small random displacements (a different instant of the same flow).
inline void jitter(io::Frame& f, std::uint64_t seed, double amplitude) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g;
  auto& p = f.particles;
  for (std::size_t k = 0; k < p.size(); ++k) {
    if (p.species[k] == io::kBed) continue;
    p.x[k] += amplitude * p.radius[k] * g(rng);
    p.y[k] += amplitude * p.radius[k] * g(rng);
    p.z[k] += amplitude * p.radius[k] * g(rng);
  }
}

}  // namespace powderflow::bench
