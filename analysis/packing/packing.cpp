#include "analysis/packing/packing.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace powderflow::analysis {

SlabGrid make_slab_grid(double z_lo, double z_hi, double bin_width) {
  if (!(bin_width > 0)) throw std::invalid_argument("profile bin width must be > 0");
  if (!(z_hi > z_lo)) throw std::invalid_argument("profile range must have z_hi > z_lo");
  SlabGrid grid;
  grid.z_lo = z_lo;
  grid.bin_width = bin_width;
  grid.n_bins = std::max(1, static_cast<int>(std::ceil((z_hi - z_lo) / bin_width - 1e-9)));
  return grid;
}

std::pair<int, int> bin_range(const SlabGrid& grid, double z1, double z2) {
  const double last = grid.n_bins - 1;
  const double lo = std::clamp(std::floor((z1 - grid.z_lo) / grid.bin_width), 0.0, last);
  const double hi = std::clamp(std::floor((z2 - grid.z_lo) / grid.bin_width), -1.0, last);
  return {static_cast<int>(lo), static_cast<int>(hi)};
}

double sphere_slab_volume(double a, double z0, double z1, double z2) {
  const double lo = std::max(z1 - z0, -a), hi = std::min(z2 - z0, a);
  if (!(lo < hi)) return 0.0;
  const auto primitive = [a](double u) { return a * a * u - u * u * u / 3.0; };
  return std::numbers::pi * (primitive(hi) - primitive(lo));
}

PackingProfile compute_packing(const io::Frame& frame, const SlabGrid& grid) {
  const auto& p = frame.particles;
  PackingProfile out;
  out.grid = grid;
  out.area = frame.box.length(0) * frame.box.length(1);
  const auto n_bins = static_cast<std::size_t>(grid.n_bins);
  for (auto& v : out.phi) v.assign(n_bins, 0.0);
  const double z_top = grid.z_hi();
  for (std::size_t k = 0; k < p.size(); ++k) {
    const auto s = static_cast<std::size_t>(p.species[k]);
    const double a = p.radius[k], z0 = p.z[k];
    const double whole = 4.0 / 3.0 * std::numbers::pi * a * a * a;
    out.volume[s] += whole;
    const auto [b_lo, b_hi] = bin_range(grid, z0 - a, z0 + a);
    for (int b = b_lo; b <= b_hi; ++b) {
      out.phi[s][static_cast<std::size_t>(b)] += sphere_slab_volume(a, z0, grid.lower(b), grid.lower(b + 1));
    }
    // Outside = the caps below z_lo and above z_top, exactly.
    out.volume_outside[s] +=
        sphere_slab_volume(a, z0, -INFINITY, grid.z_lo) + sphere_slab_volume(a, z0, z_top, INFINITY);
  }
  const double slab = out.area * grid.bin_width;
  out.phi_mobile.assign(n_bins, 0.0);
  for (std::size_t b = 0; b < n_bins; ++b) {
    for (auto& v : out.phi) v[b] /= slab;
    out.phi_mobile[b] = out.phi[io::kBulk][b] + out.phi[io::kLubricant][b];
  }
  return out;
}

}  // namespace powderflow::analysis
