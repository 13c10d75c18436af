#include "analysis/profiles/profiles.h"

#include <cmath>
#include <limits>
#include <numbers>

namespace powderflow::analysis {

VelocityProfile compute_velocity_profile(const io::Frame& frame, const SlabGrid& grid) {
  const auto& p = frame.particles;
  const auto n_bins = static_cast<std::size_t>(grid.n_bins);
  VelocityProfile out;
  out.grid = grid;
  std::array<std::array<std::vector<double>, 3>, io::kNumSpecies> momentum;
  std::array<std::vector<double>, io::kNumSpecies> fluctuation;
  for (std::size_t s = 0; s < io::kNumSpecies; ++s) {
    out.mass[s].assign(n_bins, 0.0);
    for (auto& m : momentum[s]) m.assign(n_bins, 0.0);
    fluctuation[s].assign(n_bins, 0.0);
  }
  // Calls f(bin, mass share) for each bin particle k reaches.
  const auto for_each_share = [&](std::size_t k, auto&& f) {
    const double a = p.radius[k], z0 = p.z[k];
    const double per_volume = p.mass[k] / (4.0 / 3.0 * std::numbers::pi * a * a * a);
    const auto [b_lo, b_hi] = bin_range(grid, z0 - a, z0 + a);
    for (int b = b_lo; b <= b_hi; ++b) {
      const double share = per_volume * sphere_slab_volume(a, z0, grid.lower(b), grid.lower(b + 1));
      if (share > 0) f(static_cast<std::size_t>(b), share);
    }
  };
  for (std::size_t k = 0; k < p.size(); ++k) {
    const auto s = static_cast<std::size_t>(p.species[k]);
    for_each_share(k, [&](std::size_t b, double m) {
      out.mass[s][b] += m;
      momentum[s][0][b] += m * p.vx[k];
      momentum[s][1][b] += m * p.vy[k];
      momentum[s][2][b] += m * p.vz[k];
    });
  }
  std::array<std::array<std::vector<double>, 3>, io::kNumSpecies> mean;
  for (std::size_t s = 0; s < io::kNumSpecies; ++s) {
    for (std::size_t c = 0; c < 3; ++c) {
      mean[s][c].resize(n_bins);
      for (std::size_t b = 0; b < n_bins; ++b) {
        mean[s][c][b] = out.mass[s][b] > 0 ? momentum[s][c][b] / out.mass[s][b] : 0.0;
      }
    }
  }
  for (std::size_t k = 0; k < p.size(); ++k) {
    const auto s = static_cast<std::size_t>(p.species[k]);
    for_each_share(k, [&](std::size_t b, double m) {
      const double dx = p.vx[k] - mean[s][0][b], dy = p.vy[k] - mean[s][1][b], dz = p.vz[k] - mean[s][2][b];
      fluctuation[s][b] += m * (dx * dx + dy * dy + dz * dz);
    });
  }
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t s = 0; s < io::kNumSpecies; ++s) {
    out.vx[s].resize(n_bins);
    out.temperature[s].resize(n_bins);
    for (std::size_t b = 0; b < n_bins; ++b) {
      const bool empty = !(out.mass[s][b] > 0);
      out.vx[s][b] = empty ? kNaN : mean[s][0][b];
      out.temperature[s][b] = empty ? kNaN : fluctuation[s][b] / (3 * out.mass[s][b]);
    }
  }
  return out;
}

}  // namespace powderflow::analysis
