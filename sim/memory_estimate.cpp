#include "sim/memory_estimate.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

namespace powderflow::sim {
namespace {

// Per particle (bytes), from the arrays that scale with N:
//   sim::Particles: id 8, species 4, drained 1, radius, mass, inv_mass,
//     inv_inertia 32, x v omega force torque 15 x 8 = 120                   165
//   rebuild trigger positions (3 x 8), neighbour-list and incidence offsets
//     (2 x 4), cell binning (8)                                              40
//   wall and side-wall shear histories, 3 x (3 x 8)                           72
//   io::Frame copies alive at once: the initial frame, an output frame and a
//     checkpoint frame, 3 x 100                                              300
//   H5MD writer: interleaved [N][3] buffers and deflate output, 4 x 24        96
constexpr double kParticleBytes = 165 + 40 + 72 + 300 + 96;
// Per neighbour pair: first/second 8, incidence 8, shear 24, touching flag 1,
// pair force and torque 48, and the checkpoint's contact history 40; vectors
// grown by doubling may hold up to twice that (counted once: at dense packing
// the pairs per particle below already bound the average from above).
constexpr double kPairBytes = 8 + 8 + 24 + 1 + 48 + 40;
// With rolling friction in some pair: the pair's rolling torque, 24.
constexpr double kRollingPairBytes = 24;
// Verlet pairs per particle at random close packing with the 0.2 d skin,
// averaged over a bulk + lubricant mix: an upper value, checked against the
// peak RSS of real runs in tests/reliability/memory_limit_test.cpp.
constexpr double kPairsPerParticle = 6.0;
// The program with its libraries (VTK, HDF5, Boost) and HDF5's caches, at rest.
constexpr double kFixedBytes = 64.0 * 1024 * 1024;

}  // namespace

MemoryEstimate estimate_memory(const io::Scene& scene) {
  MemoryEstimate e;
  const double bed = std::floor(scene.length_x / scene.bed_spacing + 1e-9) *
                     std::floor(scene.length_y / scene.bed_spacing + 1e-9);
  e.particles = static_cast<std::int64_t>(bed) + scene.bulk.count + scene.lubricant.count;
  const bool rolling = io::has_rolling_friction(scene);
  e.bytes_per_particle =
      kParticleBytes + kPairsPerParticle * (kPairBytes + (rolling ? kRollingPairBytes : 0.0));
  e.fixed_bytes = kFixedBytes;
  e.total_bytes = e.fixed_bytes + e.bytes_per_particle * static_cast<double>(e.particles);
  return e;
}

double estimate_memory_bytes(const io::Scene& scene) { return estimate_memory(scene).total_bytes; }

std::optional<double> available_memory_bytes() {
  std::ifstream in("/proc/meminfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("MemAvailable:", 0) != 0) continue;
    std::istringstream fields(line.substr(13));
    double kib = 0.0;
    if (fields >> kib) return kib * 1024.0;
  }
  return std::nullopt;
}

}  // namespace powderflow::sim
