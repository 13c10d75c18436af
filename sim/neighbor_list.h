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

// Tracks displacements since the last build; a rebuild is due when any
// particle has moved more than half the skin.
// Minimum-image component of a separation on one axis (|d| < length assumed).
inline double minimum_image(double d, double length, bool periodic) {
  if (!periodic) return d;
  if (d > 0.5 * length) return d - length;
  if (d < -0.5 * length) return d + length;
  return d;
}

class RebuildTrigger {
 public:
  void reset(const Particles& p);
  bool due(const Particles& p, const io::Box& box, double skin) const;
  // The per-particle test behind due(), for loops that move particles anyway.
  // Requires reset() on the same particle set.
  bool moved_beyond(std::size_t i, const Particles& p, const io::Box& box, double skin) const {
    const double dx = minimum_image(p.x[i] - x0_[i], box.length(0), box.periodic[0]);
    const double dy = minimum_image(p.y[i] - y0_[i], box.length(1), box.periodic[1]);
    const double dz = minimum_image(p.z[i] - z0_[i], box.length(2), box.periodic[2]);
    return dx * dx + dy * dy + dz * dz > 0.25 * skin * skin;
  }
  // Positions at the last reset(), for loops that test many particles at once.
  const double* x0() const { return x0_.data(); }
  const double* y0() const { return y0_.data(); }
  const double* z0() const { return z0_.data(); }

 private:
  std::vector<double> x0_, y0_, z0_;
};

}  // namespace powderflow::sim
