#include "analysis/flow/flow.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

namespace powderflow::analysis {

double bed_top(const io::Frame& frame) {
  const auto& p = frame.particles;
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    if (p.species[k] != io::kBed) continue;
    sum += p.z[k] + p.radius[k];
    ++n;
  }
  return n > 0 ? sum / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN();
}

std::size_t drop_fallen(io::Frame& frame) {
  auto& p = frame.particles;
  const std::optional<double> bottom = io::bed_bottom(p);
  if (!bottom) return 0;
  std::size_t kept = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    if (p.species[k] != io::kBed && p.z[k] < *bottom) continue;
    if (kept != k) {
      p.id[kept] = p.id[k];
      p.species[kept] = p.species[k];
      p.radius[kept] = p.radius[k];
      p.mass[kept] = p.mass[k];
      for (auto* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz}) (*v)[kept] = (*v)[k];
    }
    ++kept;
  }
  const std::size_t dropped = p.size() - kept;
  p.resize(kept);
  return dropped;
}

namespace {

// Linear interpolation of `f` (NaN = no data) at height z between the nearest
// defined bins below and above; the nearest defined bin when one side is missing.
std::optional<double> interpolate(const SlabGrid& grid, const std::vector<double>& f, double z) {
  int below = -1, above = -1;
  for (int b = 0; b < grid.n_bins; ++b) {
    if (std::isnan(f[static_cast<std::size_t>(b)])) continue;
    if (grid.centre(b) <= z) below = b;
    if (grid.centre(b) > z && above < 0) above = b;
  }
  if (below < 0 && above < 0) return std::nullopt;
  if (below < 0) return f[static_cast<std::size_t>(above)];
  if (above < 0) return f[static_cast<std::size_t>(below)];
  const double t = (z - grid.centre(below)) / (grid.centre(above) - grid.centre(below));
  return (1 - t) * f[static_cast<std::size_t>(below)] + t * f[static_cast<std::size_t>(above)];
}

}  // namespace

FlowResult compute_flow(const PackingProfile& packing, const VelocityProfile& velocity, double base,
                        double length_y, const FlowParams& params) {
  const SlabGrid& grid = packing.grid;
  const auto& phi = packing.phi_mobile;
  const auto n = static_cast<std::size_t>(grid.n_bins);
  FlowResult out;
  out.base = std::isnan(base) ? grid.z_lo : base;

  for (std::size_t b = 0; b < n; ++b) {
    const double v = velocity.vx[io::kBulk][b];
    if (!std::isnan(v)) out.flow_rate += packing.phi[io::kBulk][b] * v * grid.bin_width;
  }
  out.flow_rate *= length_y;

  // phi_ref over the lower half of the mobile material, one diameter above the base.
  double above_base = 0;
  for (std::size_t b = 0; b < n; ++b) {
    if (grid.centre(static_cast<int>(b)) >= out.base) above_base += phi[b];
  }
  double z_half = out.base, cumulative = 0;
  for (std::size_t b = 0; b < n; ++b) {
    if (grid.centre(static_cast<int>(b)) < out.base) continue;
    cumulative += phi[b];
    z_half = grid.centre(static_cast<int>(b));
    if (cumulative >= 0.5 * above_base) break;
  }
  const auto mean_phi = [&](double z1, double z2) -> std::optional<double> {
    double sum = 0;
    int count = 0;
    for (std::size_t b = 0; b < n; ++b) {
      const double z = grid.centre(static_cast<int>(b));
      if (z >= z1 && z <= z2) {
        sum += phi[b];
        ++count;
      }
    }
    if (count == 0) return std::nullopt;
    return sum / count;
  };
  if (const auto m = mean_phi(out.base + 1.0, z_half)) {
    out.phi_reference = *m;
  } else if (const auto m0 = mean_phi(out.base, z_half)) {
    out.phi_reference = *m0;
  } else {
    for (const double v : phi) out.phi_reference = std::max(out.phi_reference, v);
  }

  const double level = params.surface_fraction * out.phi_reference;
  out.free_surface = grid.z_lo;
  for (int b = grid.n_bins - 1; b >= 0; --b) {
    const double f = phi[static_cast<std::size_t>(b)];
    if (f < level || !(level > 0)) continue;
    if (b == grid.n_bins - 1) {
      out.free_surface = grid.z_hi();
    } else {
      const double f_up = phi[static_cast<std::size_t>(b) + 1];
      out.free_surface = grid.centre(b) + (f - level) / (f - f_up) * grid.bin_width;
    }
    break;
  }

  const auto& vx = velocity.vx[io::kBulk];
  out.surface_velocity = interpolate(grid, vx, out.free_surface).value_or(0.0);
  out.layer_bottom = out.free_surface;
  if (out.surface_velocity > 0) {
    const double threshold = params.velocity_fraction * out.surface_velocity;
    int previous = -1;
    for (int b = 0; b < grid.n_bins; ++b) {
      const double v = vx[static_cast<std::size_t>(b)];
      if (grid.centre(b) < out.base || std::isnan(v)) continue;
      if (v >= threshold) {
        if (previous < 0) {
          out.layer_bottom = out.base;
        } else {
          const double v0 = vx[static_cast<std::size_t>(previous)];
          out.layer_bottom =
              grid.centre(previous) + (threshold - v0) / (v - v0) * (grid.centre(b) - grid.centre(previous));
        }
        break;
      }
      previous = b;
    }
  }
  out.thickness = std::max(0.0, out.free_surface - out.layer_bottom);

  if (out.thickness > 0) {
    const auto [first, last] = bin_range(grid, out.layer_bottom, out.free_surface);
    for (int b = first; b <= last; ++b) {
      const double lo = std::max(grid.lower(b), out.layer_bottom),
                   hi = std::min(grid.lower(b + 1), out.free_surface);
      if (hi <= lo) continue;
      const double v = vx[static_cast<std::size_t>(b)];
      out.layer_flow_rate +=
          (std::isnan(v) ? interpolate(grid, vx, grid.centre(b)).value_or(0.0) : v) * (hi - lo);
    }
    out.layer_flow_rate *= length_y;
  }

  double weight = 0, momentum = 0;
  for (int b = 0; b < grid.n_bins && grid.centre(b) <= out.base + 0.5; ++b) {
    const double v = vx[static_cast<std::size_t>(b)], w = packing.phi[io::kBulk][static_cast<std::size_t>(b)];
    if (std::isnan(v) || !(w > 0)) continue;
    weight += w;
    momentum += w * v;
  }
  out.slip_velocity = weight > 0 ? momentum / weight : std::numeric_limits<double>::quiet_NaN();
  return out;
}

}  // namespace powderflow::analysis
