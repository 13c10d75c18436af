// Flowing layer and bulk flow rate from the profiles of one frame
// (docs/analysis.md §Flowing layer and flow rate; dem-anchors §8.3).
//
//   base b        top of the bed: mean over bed particles of z + r (the grid's
//                 lower edge when there is no bed)
//   phi_ref       mean of phi_mobile over the bins with centres in
//                 [b + 1 d_p, z_half], z_half = the height below which half of
//                 the mobile solid volume above b lies (if no bin: [b, z_half];
//                 if still none: the largest phi_mobile)
//   free surface  z_s = highest height where phi_mobile falls to
//                 surface_fraction * phi_ref (linear between bin centres)
//   v_s           bulk v_x at z_s (linear between non-empty bins)
//   layer bottom  z_b = lowest height >= b where bulk v_x reaches
//                 velocity_fraction * v_s (b itself if the first bin above b does)
//   thickness     h = z_s - z_b (0 when v_s <= 0)
//   slip          v_b = bulk v_x averaged (weight phi_bulk) over the bins with
//                 centres at most d_p/2 above b: the bulk touching the bed,
//                 spheres sunk in its pockets included. v_b / v_s near 1 is a
//                 plug sliding on the bed (NaN: no bulk there)
//   flow rate     Q_p = L_y sum_bins phi_bulk(z) v_x,bulk(z) dz, d_p^3/tau
//                 (= sum_i V_i v_x,i / L_x for bulk particles inside the grid)
//   layer flow    Q_layer = L_y int_{z_b}^{z_s} v_x,bulk(z) dz: the paper's
//                 "width x thickness" times the velocity profile, with the
//                 layer taken as solid (phi not counted), so it grows when the
//                 layer dilates at the same velocities; bins without bulk take
//                 the value interpolated at their centre, partial bins pro rata
#pragma once

#include "analysis/packing/packing.h"
#include "analysis/profiles/profiles.h"
#include "io/frame.h"

namespace powderflow::analysis {

struct FlowParams {
  double velocity_fraction = 0.05;
  double surface_fraction = 0.5;
};

struct FlowResult {
  double base = 0;
  double phi_reference = 0;
  double free_surface = 0;
  double surface_velocity = 0;
  double layer_bottom = 0;
  double thickness = 0;
  double flow_rate = 0;
  double layer_flow_rate = 0;
  double slip_velocity = 0;
};

// Top of the bed (mean z + r of bed particles); NaN without bed particles.
double bed_top(const io::Frame& frame);

// Removes the particles that fell out of the chute: mobile ones whose centre
// lies below the bed's bottom (the lowest bed sphere's z - r), where only a
// particle that passed through the bed's holes can be (the engine freezes
// them a little lower, bed.drain_depth). Returns how many; none without a bed.
std::size_t drop_fallen(io::Frame& frame);

FlowResult compute_flow(const PackingProfile& packing, const VelocityProfile& velocity, double base,
                        double length_y, const FlowParams& params);

}  // namespace powderflow::analysis
