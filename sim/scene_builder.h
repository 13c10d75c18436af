// The initial state of a chute run (paper, sec. 2): a rough bed of fixed
// spheres, bulk spheres on a staggered lattice inside the side walls, and the
// lubricant attached to bulk surfaces or scattered in the free space. All
// randomness comes from scene.seed. Choices: docs/physics.md, "Engine".
#pragma once

#include <cstdint>

#include "io/frame.h"
#include "io/scene.h"

namespace powderflow::sim {

// Simple cubic bed in the x-y plane at z = 0 (centres), spanning the box.
struct BedLattice {
  int nx = 0, ny = 0;
  double pitch = 1.0;
  double radius = 0.5;
  std::size_t count() const { return static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny); }
};
// Throws unless both box lengths are whole multiples of bed_spacing (to 1e-9)
// and bed_spacing >= bed_diameter (touching or spaced spheres).
BedLattice bed_lattice(const io::Scene& scene);

struct FillReport {
  std::size_t bed = 0, bulk = 0, lubricant = 0;
  std::size_t lubricant_attached = 0;  // of lubricant: placed touching a bulk particle
  double top = 0.0;                    // highest particle surface before settling, d_p
};

// Ids 0.. in the order bed, bulk, lubricant; species kBed, kBulk, kLubricant.
// Every particle lies inside 0 <= x < Lx (clear of the side walls), 0 <= y < Ly
// and above the bed, without overlaps (attached lubricant overlaps its host by
// the SJKR equilibrium overlap). Velocities are zero. The frame's box is
// [0, Lx) x [0, Ly) x [0, top], periodic in x and y.
io::Frame build_chute(const io::Scene& scene, FillReport* report = nullptr);

}  // namespace powderflow::sim
