// Contact network of one frame (docs/analysis.md §Contacts).
//
// A contact is an overlap: centre distance D < r_i + r_j (paper §3), measured
// with the minimum image along periodic axes. Because overlaps in settled
// lubricant are ~1e-6 d_p (PHYSICS.md, last lesson), counts are also given
// against a gap tolerance: n(eps) counts pairs with D - r_i - r_j < eps * min(r_i, r_j).
//
// Search: two cell grids (bulk-size and lubricant-size particles) so a 10:1
// size ratio costs linear time: small-small and large-large pairs on their own
// grid, large-small pairs by scanning the small grid around each large particle.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "io/frame.h"

namespace powderflow::analysis {

using SpeciesPairCounts = std::array<std::array<std::int64_t, io::kNumSpecies>, io::kNumSpecies>;

struct ContactParams {
  // eps values for n(eps), fractions of the smaller radius; 0 = overlap.
  std::vector<double> gap_tolerances{0.0, 1e-4, 1e-3, 1e-2};
};

// Pairs with gap < max(eps) * min(r_i, r_j), i < j as particle indices.
struct PairList {
  std::vector<std::int32_t> i, j;
  std::vector<double> gap;  // D - r_i - r_j, d_p (negative = overlap)
  std::size_t size() const { return i.size(); }
};

struct ContactResult {
  SpeciesPairCounts count{};  // overlapping pairs by species codes, symmetric
  std::vector<double> gap_tolerances;
  std::vector<SpeciesPairCounts> count_within;  // per tolerance: pairs with gap < eps min(r), symmetric
  // coordination[k][s]: overlaps of particle k with particles of species s
  std::vector<std::array<std::int32_t, io::kNumSpecies>> coordination;
  PairList pairs;

  std::int64_t n(int a, int b) const {
    return count[static_cast<std::size_t>(a)][static_cast<std::size_t>(b)];
  }
};

// Throws std::invalid_argument if a periodic box length is below twice the
// search cutoff (minimum image would miss or double-count pairs).
ContactResult compute_contacts(const io::Frame& frame, const ContactParams& params);

// Separation along one axis under the minimum-image convention.
inline double minimum_image(double d, double length, bool periodic) {
  return periodic ? d - length * std::nearbyint(d / length) : d;
}

}  // namespace powderflow::analysis
