#include "sim/space_filling_curve.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace powderflow::sim {

std::uint64_t morton_key(double x, double y, double z, double cell) {
  auto spread = [](std::uint64_t v) {
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffULL;
    v = (v | v << 16) & 0x1f0000ff0000ffULL;
    v = (v | v << 8) & 0x100f00f00f00f00fULL;
    v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
    v = (v | v << 2) & 0x1249249249249249ULL;
    return v;
  };
  auto q = [cell](double c) { return static_cast<std::uint64_t>(std::max(0.0, std::floor(c / cell))); };
  return spread(q(x)) | spread(q(y)) << 1 | spread(q(z)) << 2;
}

std::vector<std::uint32_t> morton_order(const std::vector<double>& x, const std::vector<double>& y,
                                        const std::vector<double>& z, double cell) {
  const std::size_t n = x.size();
  std::vector<std::uint32_t> order(n);
  if (n == 0) return order;
  const double lo_x = *std::min_element(x.begin(), x.end());
  const double lo_y = *std::min_element(y.begin(), y.end());
  const double lo_z = *std::min_element(z.begin(), z.end());
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keys(n);
  for (std::size_t i = 0; i < n; ++i) {
    keys[i] = {morton_key(x[i] - lo_x, y[i] - lo_y, z[i] - lo_z, cell), static_cast<std::uint32_t>(i)};
  }
  std::sort(keys.begin(), keys.end());
  for (std::size_t k = 0; k < n; ++k) order[k] = keys[k].second;
  return order;
}

}  // namespace powderflow::sim
