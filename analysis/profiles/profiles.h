// Velocity and granular-temperature profiles across the layer (docs/analysis.md
// §Profiles). Each particle contributes to a bin in proportion to the part of
// its volume inside the bin (the slab volumes of analysis/packing), so a bin's
// mass is sum_i m_i V_i,bin / V_i.
#pragma once

#include <array>
#include <vector>

#include "analysis/packing/packing.h"
#include "io/frame.h"

namespace powderflow::analysis {

struct VelocityProfile {
  SlabGrid grid;
  // By species code and bin; vx and temperature are NaN where the bin holds
  // no mass of that species.
  std::array<std::vector<double>, io::kNumSpecies> mass;  // m_p
  std::array<std::vector<double>, io::kNumSpecies> vx;    // mass-weighted mean, sqrt(g d_p)
  // (1/3) mass-weighted mean of |v - <v>_bin|^2, g d_p
  std::array<std::vector<double>, io::kNumSpecies> temperature;
};

VelocityProfile compute_velocity_profile(const io::Frame& frame, const SlabGrid& grid);

}  // namespace powderflow::analysis
