// Random particle sets for the neighbour-list and contact-history tests.
#pragma once

#include <cstdint>
#include <random>

#include "io/frame.h"
#include "sim/particles.h"

namespace powderflow::test {

// A random 10:1 mixture: bulk radii 0.425..0.575, lubricant 0.05, a few fixed
// bed spheres; positions uniform in the box (overlaps allowed: only geometry).
inline sim::Particles random_mixture(std::size_t n_big, std::size_t n_small, std::size_t n_fixed,
                                     const io::Box& box, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  sim::Particles p;
  const std::size_t n = n_big + n_small + n_fixed;
  p.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    p.id[i] = static_cast<std::int64_t>(1000 + 7 * i);  // ids differ from indices
    p.radius[i] = i < n_big ? 0.5 * (1.0 + 0.15 * (2.0 * u(rng) - 1.0)) : (i < n_big + n_small ? 0.05 : 0.5);
    p.species[i] = i < n_big ? io::kBulk : (i < n_big + n_small ? io::kLubricant : io::kBed);
    p.inv_mass[i] = i < n_big + n_small ? 1.0 : 0.0;
    p.x[i] = box.lo[0] + u(rng) * box.length(0);
    p.y[i] = box.lo[1] + u(rng) * box.length(1);
    p.z[i] = box.lo[2] + u(rng) * box.length(2);
  }
  return p;
}

}  // namespace powderflow::test
