// Hand-built frames for the analysis tests.
#pragma once

#include <cmath>
#include <cstdint>

#include "io/frame.h"

namespace powderflow::analysis::testing {

inline io::Frame empty_frame(double lx, double ly, double lz, bool periodic_z = false) {
  io::Frame f;
  f.box.lo = {0, 0, 0};
  f.box.hi = {lx, ly, lz};
  f.box.periodic = {true, true, periodic_z};
  return f;
}

// Appends one particle; mass from density 6/pi (m = 1 for d = 1) unless given.
inline std::size_t add_particle(io::Frame& f, int species, double r, double x, double y, double z,
                                double vx = 0, double vy = 0, double vz = 0, double mass = -1) {
  auto& p = f.particles;
  const std::size_t k = p.size();
  p.resize(k + 1);
  p.id[k] = static_cast<std::int64_t>(k) + 1;
  p.species[k] = species;
  p.radius[k] = r;
  p.mass[k] = mass > 0 ? mass : 6.0 / M_PI * 4.0 / 3.0 * M_PI * r * r * r;
  p.x[k] = x;
  p.y[k] = y;
  p.z[k] = z;
  p.vx[k] = vx;
  p.vy[k] = vy;
  p.vz[k] = vz;
  p.wx[k] = p.wy[k] = p.wz[k] = 0;
  return k;
}

// n x n x m simple cubic lattice, pitch a, centres at (i + 0.5) a (+ z0 in z).
inline io::Frame cubic_lattice(int n, int m, double a, double r, bool periodic_z, double z0 = 0) {
  io::Frame f = empty_frame(n * a, n * a, m * a, periodic_z);
  f.box.lo[2] = z0;
  f.box.hi[2] = z0 + m * a;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < m; ++k)
        add_particle(f, io::kBulk, r, (i + 0.5) * a, (j + 0.5) * a, z0 + (k + 0.5) * a);
  return f;
}

}  // namespace powderflow::analysis::testing
