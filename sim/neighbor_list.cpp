#include "sim/neighbor_list.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace powderflow::sim {
namespace {

using Pair = std::pair<std::uint32_t, std::uint32_t>;

// A uniform grid over a subset of the particles (counting sort by cell).
class CellGrid {
 public:
  CellGrid(const Particles& p, const std::vector<std::uint32_t>& members, const io::Box& box,
           double min_cell) {
    for (int a = 0; a < 3; ++a) {
      periodic_[a] = box.periodic[a];
      if (periodic_[a]) {
        lo_[a] = box.lo[a];
        const double length = box.length(a);
        n_[a] = std::max(1, static_cast<int>(std::floor(length / min_cell)));
        width_[a] = length / n_[a];
      } else {
        const std::vector<double>& c = coord(p, a);
        double lo = 0.0, hi = 0.0;
        if (!members.empty()) {
          lo = hi = c[members[0]];
          for (auto m : members) {
            lo = std::min(lo, c[m]);
            hi = std::max(hi, c[m]);
          }
        }
        lo_[a] = lo;
        n_[a] = std::max(1, std::min(static_cast<int>(std::floor((hi - lo) / min_cell)), 1 << 16));
        width_[a] = hi > lo ? (hi - lo) / n_[a] : min_cell;
      }
    }
    const std::size_t num_cells = static_cast<std::size_t>(n_[0]) * n_[1] * n_[2];
    start_.assign(num_cells + 1, 0);
    std::vector<std::uint32_t> cell_of(members.size());
    for (std::size_t k = 0; k < members.size(); ++k) {
      const auto m = members[k];
      cell_of[k] = cell_index(index(0, p.x[m]), index(1, p.y[m]), index(2, p.z[m]));
      ++start_[cell_of[k] + 1];
    }
    for (std::size_t c = 0; c < num_cells; ++c) start_[c + 1] += start_[c];
    members_.resize(members.size());
    std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t k = 0; k < members.size(); ++k) members_[fill[cell_of[k]]++] = members[k];
  }

  // Calls f(j) for every member j in a cell that may hold a point within
  // `reach` of (px, py, pz); each member at most once.
  template <class F>
  void for_each_near(double px, double py, double pz, double reach, F&& f) const {
    int first[3], count[3];
    const double pos[3] = {px, py, pz};
    for (int a = 0; a < 3; ++a) {
      int k0 = static_cast<int>(std::floor((pos[a] - reach - lo_[a]) / width_[a]));
      int k1 = static_cast<int>(std::floor((pos[a] + reach - lo_[a]) / width_[a]));
      if (periodic_[a]) {
        first[a] = k0;
        count[a] = std::min(k1 - k0 + 1, n_[a]);
      } else {
        k0 = std::clamp(k0, 0, n_[a] - 1);
        k1 = std::clamp(k1, 0, n_[a] - 1);
        first[a] = k0;
        count[a] = k1 - k0 + 1;
      }
    }
    for (int dz = 0; dz < count[2]; ++dz) {
      const int cz = wrap(2, first[2] + dz);
      for (int dy = 0; dy < count[1]; ++dy) {
        const int cy = wrap(1, first[1] + dy);
        for (int dx = 0; dx < count[0]; ++dx) {
          const int cx = wrap(0, first[0] + dx);
          const std::size_t c = cell_index(cx, cy, cz);
          for (std::uint32_t k = start_[c]; k < start_[c + 1]; ++k) f(members_[k]);
        }
      }
    }
  }

 private:
  static const std::vector<double>& coord(const Particles& p, int a) {
    return a == 0 ? p.x : (a == 1 ? p.y : p.z);
  }
  int index(int a, double c) const {
    const int k = static_cast<int>(std::floor((c - lo_[a]) / width_[a]));
    return std::clamp(k, 0, n_[a] - 1);
  }
  int wrap(int a, int k) const {
    if (!periodic_[a]) return k;
    k %= n_[a];
    return k < 0 ? k + n_[a] : k;
  }
  std::size_t cell_index(int cx, int cy, int cz) const {
    return (static_cast<std::size_t>(cz) * n_[1] + cy) * n_[0] + cx;
  }

  double lo_[3], width_[3];
  int n_[3];
  bool periodic_[3];
  std::vector<std::uint32_t> start_, members_;
};

}  // namespace

NeighborList build_neighbor_list(const Particles& p, const io::Box& box, double skin) {
  const std::size_t n = p.size();
  NeighborList list;
  list.skin = skin;
  list.offsets.assign(n + 1, 0);
  list.incident_offsets.assign(n + 1, 0);
  if (n == 0) return list;

  const auto [rmin_it, rmax_it] = std::minmax_element(p.radius.begin(), p.radius.end());
  const double r_min = *rmin_it, r_max = *rmax_it;
  // Split only when sizes differ enough for separate grids to pay off.
  const double threshold = r_max > 2.0 * r_min ? std::sqrt(r_min * r_max) : r_max;
  std::vector<std::uint32_t> small, large;
  double r_small = 0.0, r_large = 0.0;
  for (std::uint32_t i = 0; i < n; ++i) {
    if (!p.drained.empty() && p.drained[i]) continue;
    if (p.radius[i] < threshold) {
      small.push_back(i);
      r_small = std::max(r_small, p.radius[i]);
    } else {
      large.push_back(i);
      r_large = std::max(r_large, p.radius[i]);
    }
  }
  for (int a = 0; a < 3; ++a) {
    if (box.periodic[a] && 2.0 * (2.0 * r_max + skin) >= box.length(a)) {
      std::ostringstream msg;
      msg << "box length " << box.length(a) << " along "
          << "xyz"[a]
          << " is too small for the minimum image convention: it must exceed twice the largest "
             "cut-off 2 r_max + skin = "
          << 2.0 * r_max + skin;
      throw std::runtime_error(msg.str());
    }
  }

  const CellGrid small_grid(p, small, box, 2.0 * r_small + skin);
  const CellGrid large_grid(p, large, box, 2.0 * r_large + skin);
  std::vector<std::uint8_t> is_small(n, 0);
  for (auto i : small) is_small[i] = 1;

  const double lx = box.length(0), ly = box.length(1), lz = box.length(2);
  const bool px = box.periodic[0], py = box.periodic[1], pz = box.periodic[2];
  auto within = [&](std::uint32_t i, std::uint32_t j) {
    const double dx = minimum_image(p.x[i] - p.x[j], lx, px);
    const double dy = minimum_image(p.y[i] - p.y[j], ly, py);
    const double dz = minimum_image(p.z[i] - p.z[j], lz, pz);
    const double cut = p.radius[i] + p.radius[j] + skin;
    return dx * dx + dy * dy + dz * dz < cut * cut;
  };

  std::vector<std::vector<Pair>> found(static_cast<std::size_t>(omp_get_max_threads()));
#pragma omp parallel if (static_cast <std::ptrdiff_t>(n) >= kParallelMinimum)
  {
    std::vector<Pair>& mine = found[static_cast<std::size_t>(omp_get_thread_num())];
#pragma omp for schedule(dynamic, 64)
    for (std::size_t ii = 0; ii < n; ++ii) {
      const auto i = static_cast<std::uint32_t>(ii);
      if (!p.drained.empty() && p.drained[i]) continue;
      const bool fixed_i = p.fixed(i);
      auto consider = [&](std::uint32_t j, bool need_greater) {
        if (j == i || (need_greater && j < i) || (fixed_i && p.fixed(j))) return;
        if (within(i, j)) mine.emplace_back(p.rank[i] < p.rank[j] ? Pair{i, j} : Pair{j, i});
      };
      if (is_small[i]) {
        small_grid.for_each_near(p.x[i], p.y[i], p.z[i], p.radius[i] + r_small + skin,
                                 [&](std::uint32_t j) { consider(j, true); });
      } else {
        small_grid.for_each_near(p.x[i], p.y[i], p.z[i], p.radius[i] + r_small + skin,
                                 [&](std::uint32_t j) { consider(j, false); });
        large_grid.for_each_near(p.x[i], p.y[i], p.z[i], p.radius[i] + r_large + skin,
                                 [&](std::uint32_t j) { consider(j, true); });
      }
    }
  }

  // Counting sort by owner, then partners by ascending rank: a canonical order.
  std::size_t num_pairs = 0;
  for (const auto& f : found) {
    num_pairs += f.size();
    for (const auto& [i, j] : f) ++list.offsets[i + 1];
  }
  for (std::size_t i = 0; i < n; ++i) list.offsets[i + 1] += list.offsets[i];
  list.first.resize(num_pairs);
  list.second.resize(num_pairs);
  std::vector<std::uint32_t> fill(list.offsets.begin(), list.offsets.end() - 1);
  for (const auto& f : found) {
    for (const auto& [i, j] : f) list.second[fill[i]++] = j;
  }
  const auto by_rank = [&p](std::uint32_t a, std::uint32_t b) { return p.rank[a] < p.rank[b]; };
  for (std::uint32_t i = 0; i < n; ++i) {
    std::sort(list.second.begin() + list.offsets[i], list.second.begin() + list.offsets[i + 1], by_rank);
    std::fill(list.first.begin() + list.offsets[i], list.first.begin() + list.offsets[i + 1], i);
  }

  // Incidence in ascending partner rank: owners visited in rank order put,
  // for each particle, the lower-ranked partners (it is their second) before
  // its own pairs (higher-ranked partners, already sorted).
  for (std::size_t q = 0; q < num_pairs; ++q) {
    ++list.incident_offsets[list.first[q] + 1];
    ++list.incident_offsets[list.second[q] + 1];
  }
  for (std::size_t i = 0; i < n; ++i) list.incident_offsets[i + 1] += list.incident_offsets[i];
  list.incident.resize(2 * num_pairs);
  std::vector<std::uint32_t> storage_of(n);
  for (std::uint32_t i = 0; i < n; ++i) storage_of[p.rank[i]] = i;
  fill.assign(list.incident_offsets.begin(), list.incident_offsets.end() - 1);
  for (const std::uint32_t i : storage_of) {
    for (auto q = list.offsets[i]; q < list.offsets[i + 1]; ++q) {
      const auto code = static_cast<std::uint32_t>(q << 1);
      list.incident[fill[i]++] = code;
      list.incident[fill[list.second[q]]++] = code | 1u;
    }
  }
  return list;
}

void RebuildTrigger::reset(const Particles& p) {
  x0_ = p.x;
  y0_ = p.y;
  z0_ = p.z;
}

DisplacementBox RebuildTrigger::displacements(const Particles& p, const io::Box& box) const {
  DisplacementBox b;
  const double* x[3] = {p.x.data(), p.y.data(), p.z.data()};
  const double* x0[3] = {x0_.data(), y0_.data(), z0_.data()};
  for (int a = 0; a < 3; ++a) {
    double lo = 0.0, hi = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double d = minimum_image(x[a][i] - x0[a][i], box.length(a), box.periodic[a]);
      lo = i == 0 ? d : std::min(lo, d);
      hi = i == 0 ? d : std::max(hi, d);
    }
    b.lo[a] = lo;
    b.hi[a] = hi;
  }
  return b;
}

bool RebuildTrigger::due(const Particles& p, const io::Box& box, double skin) const {
  if (x0_.size() != p.size()) return true;
  return displacements(p, box).rebuild_due(skin);
}

}  // namespace powderflow::sim
