// Hand-placed particles for the sim tests: lubricant shot through the bed's
// holes, appended to a built chute.
#pragma once

#include <array>
#include <vector>

#include "io/frame.h"

namespace powderflow::test {

// Appends the particles of `extra` to `f`, numbering them on from f's last id.
inline void append_particles(io::Frame& f, const io::Frame& extra) {
  auto& a = f.particles;
  const auto& b = extra.particles;
  const std::size_t n = a.size();
  a.resize(n + b.size());
  for (std::size_t k = 0; k < b.size(); ++k) {
    a.id[n + k] = static_cast<std::int64_t>(n + k);
    a.species[n + k] = b.species[k];
    a.radius[n + k] = b.radius[k];
    a.mass[n + k] = b.mass[k];
    for (auto field : {&io::ParticleArrays::x, &io::ParticleArrays::y, &io::ParticleArrays::z,
                       &io::ParticleArrays::vx, &io::ParticleArrays::vy, &io::ParticleArrays::vz,
                       &io::ParticleArrays::wx, &io::ParticleArrays::wy, &io::ParticleArrays::wz}) {
      (a.*field)[n + k] = (b.*field)[k];
    }
  }
}

// Lubricant spheres (r = 0.05, the seed's mass) at {x, y, z, v_z} each, at rest otherwise.
inline io::Frame lubricant_at(std::vector<std::array<double, 4>> xyz_vz) {
  io::Frame f;
  f.particles.resize(xyz_vz.size());
  auto& a = f.particles;
  for (std::size_t k = 0; k < xyz_vz.size(); ++k) {
    a.species[k] = io::kLubricant;
    a.radius[k] = 0.05;
    a.mass[k] = 1e-3 / 2.4;
    a.x[k] = xyz_vz[k][0];
    a.y[k] = xyz_vz[k][1];
    a.z[k] = xyz_vz[k][2];
    a.vz[k] = xyz_vz[k][3];
    a.vx[k] = a.vy[k] = a.wx[k] = a.wy[k] = a.wz[k] = 0.0;
  }
  return f;
}

}  // namespace powderflow::test
