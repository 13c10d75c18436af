// Packing-fraction profile phi(z) from exact sphere-slab intersection
// volumes (docs/analysis.md §Packing; dem-anchors §8.2).
#pragma once

#include <array>
#include <utility>
#include <vector>

#include "io/frame.h"

namespace powderflow::analysis {

// Bins [z_lo + b dz, z_lo + (b+1) dz), b = 0..n_bins-1, along z (normal to the bed).
struct SlabGrid {
  double z_lo = 0;
  double bin_width = 0.1;  // d_p
  int n_bins = 0;
  double lower(int b) const { return z_lo + b * bin_width; }
  double centre(int b) const { return z_lo + (b + 0.5) * bin_width; }
  double z_hi() const { return lower(n_bins); }
};

// Bins of width `bin_width` covering [z_lo, z_hi] (the last bin may reach past z_hi).
// Throws std::invalid_argument for a non-positive width or an empty range.
SlabGrid make_slab_grid(double z_lo, double z_hi, double bin_width);

// Bins that [z1, z2] can touch, clamped to the grid (empty: first > second).
std::pair<int, int> bin_range(const SlabGrid& grid, double z1, double z2);

// Volume of the sphere of radius a centred at z0 inside the slab [z1, z2]:
// pi [a^2 u - u^3/3] between u = max(z1 - z0, -a) and min(z2 - z0, a).
double sphere_slab_volume(double a, double z0, double z1, double z2);

struct PackingProfile {
  SlabGrid grid;
  double area = 0;  // L_x L_y, d_p^2
  // phi[s][b]: solid fraction of species s (bulk, lubricant, bed) in bin b.
  std::array<std::vector<double>, io::kNumSpecies> phi;
  std::vector<double> phi_mobile;                        // bulk + lubricant: the bed is reported apart
  std::array<double, io::kNumSpecies> volume{};          // total solid volume per species, d_p^3
  std::array<double, io::kNumSpecies> volume_outside{};  // of it, outside the grid
};

PackingProfile compute_packing(const io::Frame& frame, const SlabGrid& grid);

}  // namespace powderflow::analysis
