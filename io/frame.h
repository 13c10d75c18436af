// Plain data that crosses library boundaries: one snapshot of the particles.
// Units throughout powderflow: bulk diameter d_p, bulk mass m_p, gravity g,
// time tau = sqrt(d_p/g).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace powderflow::io {

// Species codes are indices into Frame::species_names. The chute scenes use
// these three; readers of foreign files map their types onto them.
inline constexpr int kBulk = 0;
inline constexpr int kLubricant = 1;
inline constexpr int kBed = 2;  // frozen base particles (bulk material)
inline constexpr int kNumSpecies = 3;
inline const std::array<std::string, kNumSpecies> kSpeciesNames = {"bulk", "lubricant", "bed"};

// Structure-of-arrays particle storage. resize() is the one place arrays grow.
struct ParticleArrays {
  std::vector<std::int64_t> id;
  std::vector<std::int32_t> species;
  std::vector<double> radius;
  std::vector<double> mass;
  std::vector<double> x, y, z;
  std::vector<double> vx, vy, vz;
  std::vector<double> wx, wy, wz;  // angular velocity, 1/tau

  std::size_t size() const { return id.size(); }
  void resize(std::size_t n) {
    id.resize(n);
    species.resize(n);
    radius.resize(n);
    mass.resize(n);
    for (auto* v : {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz}) v->resize(n);
  }
};

// Axis-aligned box [lo, hi). Periodic axes wrap; open axes (z) are unbounded
// for the physics but lo/hi still record the region of interest.
struct Box {
  std::array<double, 3> lo{0, 0, 0};
  std::array<double, 3> hi{1, 1, 1};
  std::array<bool, 3> periodic{true, true, false};
  double length(int axis) const { return hi[axis] - lo[axis]; }
};

// The lowest point of the bed (min z - r over bed particles); nullopt
// without a bed. Below it is out of the chute (engine drain, analysis, export).
inline std::optional<double> bed_bottom(const ParticleArrays& p) {
  std::optional<double> bottom;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.species[i] == kBed && (!bottom || p.z[i] - p.radius[i] < *bottom)) bottom = p.z[i] - p.radius[i];
  }
  return bottom;
}

struct Frame {
  std::int64_t step = 0;
  double time = 0.0;  // tau
  Box box;
  std::vector<std::string> species_names{kSpeciesNames.begin(), kSpeciesNames.end()};
  bool has_angular_velocity = true;
  ParticleArrays particles;
};

// Pairwise contact history, flat SoA keyed by particle ids (i < j by id), so it
// survives reordering and neighbour-list rebuilds.
struct ContactHistory {
  std::vector<std::int64_t> id_i, id_j;
  std::vector<double> sx, sy, sz;  // tangential spring displacement, d_p
  std::size_t size() const { return id_i.size(); }
};

// Everything a run needs to continue bit-for-bit: the full-precision state,
// the contact history, and the engine's own counters/RNG as opaque text.
struct Checkpoint {
  Frame frame;
  ContactHistory history;
  std::string engine_state;
};

}  // namespace powderflow::io
