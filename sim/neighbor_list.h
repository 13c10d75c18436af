// Candidate contact pairs: a Verlet list built from cell grids, stored as a
// half list in CSR form. Positions must lie inside the box on periodic axes.
//
// Two grids keep a 10:1 size ratio cheap: particles are split into "small"
// and "large" by radius; small-small pairs are found in a grid of small
// particles with small cells, every pair involving a large particle through
// the large particle's search (of the small grid and of a grid of large
// particles with large cells). Lubricant-lubricant pairs are never searched
// through bulk-sized cells. Building is linear in N.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "io/frame.h"
#include "sim/particles.h"

namespace powderflow::sim {

struct NeighborList {
  // Storage indices. Pairs p = offsets[i] .. offsets[i+1]-1 have
  // first[p] == i and rank[i] < rank[second[p]] (Particles::rank); within one
  // i the partners' ranks ascend. The pair set depends only on the positions,
  // never on the order cells were visited.
  std::vector<std::uint32_t> offsets;  // size n + 1
  std::vector<std::uint32_t> first, second;
  // Pairs touching particle k: incident[incident_offsets[k] .. incident_offsets[k+1]-1],
  // each (pair index << 1) | (k == second[p]), partners' ranks ascending.
  std::vector<std::uint32_t> incident_offsets;
  std::vector<std::uint32_t> incident;
  double skin = 0.0;

  std::size_t num_pairs() const { return first.size(); }
};

// All pairs (i, j) with |x_i - x_j| < r_i + r_j + skin (minimum image on
// periodic axes), except pairs of two fixed particles and pairs with a
// drained particle (Particles::drained; an empty array means none). Throws if the box is
// too small for the minimum image convention (cut-off >= half a box length).
NeighborList build_neighbor_list(const Particles& p, const io::Box& box, double skin);

// Minimum-image component of a separation on one axis (|d| < length assumed).
inline double minimum_image(double d, double length, bool periodic) {
  if (!periodic) return d;
  if (d > 0.5 * length) return d - length;
  if (d < -0.5 * length) return d + length;
  return d;
}

// A list built with skin s holds every pair that can touch while each pair's
// relative displacement since the build stays below s. Relative displacement
// does not depend on the frame: with U any common shift,
//   |dx_i - dx_j| <= |dx_i - U| + |dx_j - U| <= 2 max_k |dx_k - U|.
// Taking U as the middle of the displacements' bounding box, max_k |dx_k - U|
// is at most the box's half-diagonal, so a rebuild is due once that exceeds
// s / 2. A chute flow slides over a fixed bed: the lab-frame test (U = 0)
// fires up to twice as often, and a flow translating as a whole never fires
// this one.
struct DisplacementBox {
  double lo[3] = {0.0, 0.0, 0.0}, hi[3] = {0.0, 0.0, 0.0};
  // Squared half-diagonal.
  double half_diagonal2() const {
    const double a = 0.5 * (hi[0] - lo[0]), b = 0.5 * (hi[1] - lo[1]), c = 0.5 * (hi[2] - lo[2]);
    return a * a + b * b + c * c;
  }
  bool rebuild_due(double skin) const { return half_diagonal2() > 0.25 * skin * skin; }
};

class RebuildTrigger {
 public:
  void reset(const Particles& p);
  // The displacements since reset() (minimum image on periodic axes) and
  // their bounding box; due() when it calls for a rebuild.
  DisplacementBox displacements(const Particles& p, const io::Box& box) const;
  bool due(const Particles& p, const io::Box& box, double skin) const;
  // Positions at the last reset(), for loops that move particles anyway.
  const double* x0() const { return x0_.data(); }
  const double* y0() const { return y0_.data(); }
  const double* z0() const { return z0_.data(); }

 private:
  std::vector<double> x0_, y0_, z0_;
};

}  // namespace powderflow::sim
