// The engine's particle storage: structure of arrays, one array per component,
// plus the per-particle quantities only the time loop needs (inverse mass and
// inertia, force and torque accumulators). The engine re-sorts storage along
// a space-filling curve at neighbour rebuilds; `rank` (the index in the
// initial frame) is the canonical order that pair orientation and every sum
// follow, so results do not depend on the storage order.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace powderflow::sim {

// Loops shorter than this run serially: for tiny systems the cost of an
// OpenMP fork/join exceeds the work.
inline constexpr std::ptrdiff_t kParallelMinimum = 256;

struct Particles {
  std::vector<std::int64_t> id;
  std::vector<std::int32_t> species;
  std::vector<double> radius;
  std::vector<double> inv_radius;   // 1 / radius (the contact law's R* without divisions)
  std::vector<double> mass;         // m_p; for fixed particles the material mass (output only)
  std::vector<double> inv_mass;     // 0 for fixed (bed) particles
  std::vector<double> inv_inertia;  // 1 / (2/5 m r^2), 0 for fixed particles
  std::vector<double> x, y, z;
  std::vector<double> vx, vy, vz;
  std::vector<double> wx, wy, wz;
  std::vector<double> fx, fy, fz;  // total force of the last force evaluation
  std::vector<double> tx, ty, tz;  // total torque of the last force evaluation
  std::vector<std::uint32_t> rank;  // index in the initial frame: a permutation of 0..n-1
  // 1: fell out of the chute (Engine, bed.drain_depth): fixed where it
  // crossed, in no pair and no grid, still written in every frame.
  std::vector<std::uint8_t> drained;

  std::size_t size() const { return id.size(); }
  bool fixed(std::size_t i) const { return inv_mass[i] == 0.0; }
  // New particles get rank = index.
  void resize(std::size_t n) {
    const std::size_t old = rank.size();
    rank.resize(n);
    for (std::size_t i = old; i < n; ++i) rank[i] = static_cast<std::uint32_t>(i);
    id.resize(n);
    species.resize(n);
    drained.resize(n);
    for (auto* v : {&radius, &inv_radius, &mass, &inv_mass, &inv_inertia, &x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &fx,
                    &fy, &fz, &tx, &ty, &tz}) {
      v->resize(n);
    }
  }
};

}  // namespace powderflow::sim
