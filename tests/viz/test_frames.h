// Small hand-made frames shared by the viz tests.
#pragma once

#include <filesystem>
#include <vector>

#include "io/frame.h"
#include "io/h5md_writer.h"

namespace powderflow::viz::testing {

// Particles at given centres; ids 10, 11, ...; velocities and angular
// velocities derived from the index so every value is distinct.
struct ParticleSpec {
  double x, y, z, radius;
  int species;
};

inline io::Frame make_frame(std::initializer_list<ParticleSpec> specs, double time = 0.0) {
  io::Frame f;
  f.time = time;
  f.step = static_cast<std::int64_t>(time * 1000);
  f.box.lo = {0, 0, 0};
  f.box.hi = {4, 2, 10};
  f.particles.resize(specs.size());
  auto& p = f.particles;
  std::size_t i = 0;
  for (const auto& s : specs) {
    p.id[i] = 10 + static_cast<std::int64_t>(i);
    p.species[i] = s.species;
    p.radius[i] = s.radius;
    p.mass[i] = s.radius * s.radius * s.radius * 8;
    p.x[i] = s.x;
    p.y[i] = s.y;
    p.z[i] = s.z;
    p.vx[i] = 1.0 + static_cast<double>(i);
    p.vy[i] = -0.5 * static_cast<double>(i);
    p.vz[i] = 0.25;
    p.wx[i] = 0.1 * static_cast<double>(i);
    p.wy[i] = 2.0;
    p.wz[i] = -3.0 - static_cast<double>(i);
    ++i;
  }
  return f;
}

// An H5MD trajectory of `frames` (same particles, increasing steps).
inline void write_trajectory(const std::filesystem::path& path, const std::vector<io::Frame>& frames) {
  io::H5mdWriterOptions options;
  options.overwrite = true;
  io::H5mdWriter writer(path.string(), io::SceneRecord{"viz test", "", {}, ""}, frames.front(), options);
  for (const auto& f : frames) writer.append(f);
  writer.close();
}

// Moves every particle by (dx, 0, dz) and sets the time: a later frame.
inline io::Frame moved(io::Frame f, double dx, double dz, double time) {
  for (std::size_t i = 0; i < f.particles.size(); ++i) {
    f.particles.x[i] += dx;
    f.particles.z[i] += dz;
  }
  f.time = time;
  f.step = static_cast<std::int64_t>(time * 1000);
  return f;
}

}  // namespace powderflow::viz::testing
