#include "analysis/contacts/contacts.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace powderflow::analysis {

namespace {

// Particles of one size class binned in a regular grid (CSR: start/members).
class CellGrid {
 public:
  CellGrid(const std::vector<std::int32_t>& subset, const std::array<const double*, 3>& pos,
           const io::Box& box, double min_cell) {
    if (subset.empty()) {
      start_.assign(2, 0);
      return;
    }
    for (int a = 0; a < 3; ++a) {
      const auto k = static_cast<std::size_t>(a);
      periodic_[k] = box.periodic[k];
      if (periodic_[k]) {
        origin_[k] = box.lo[k];
        n_[k] = std::max(1, static_cast<int>(box.length(a) / min_cell));
        cell_[k] = box.length(a) / n_[k];
      } else {
        double lo = INFINITY, hi = -INFINITY;
        for (const auto i : subset) {
          lo = std::min(lo, pos[k][i]);
          hi = std::max(hi, pos[k][i]);
        }
        origin_[k] = lo;
        cell_[k] = min_cell;
        n_[k] = static_cast<int>((hi - lo) / min_cell) + 1;
      }
    }
    const std::size_t cells = static_cast<std::size_t>(n_[0]) * n_[1] * n_[2];
    start_.assign(cells + 1, 0);
    std::vector<std::int32_t> cell_of(subset.size());
    for (std::size_t m = 0; m < subset.size(); ++m) {
      const auto i = subset[m];
      cell_of[m] = flat(coord(0, pos[0][i]), coord(1, pos[1][i]), coord(2, pos[2][i]));
      ++start_[static_cast<std::size_t>(cell_of[m]) + 1];
    }
    for (std::size_t c = 0; c < cells; ++c) start_[c + 1] += start_[c];
    members_.resize(subset.size());
    std::vector<std::int32_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t m = 0; m < subset.size(); ++m) {
      members_[static_cast<std::size_t>(fill[static_cast<std::size_t>(cell_of[m])]++)] = subset[m];
    }
  }

  // Calls f(j) for every particle j in cells overlapping [p - r, p + r]^3.
  // Members are sorted by cell with x fastest, so a run of cells along x is
  // one contiguous slice of members (two when it wraps around).
  template <typename F>
  void for_each_near(const std::array<double, 3>& p, double r, F&& f) const {
    if (members_.empty()) return;
    std::array<std::array<int, 2>, 3> range;
    for (int a = 0; a < 3; ++a) {
      const auto k = static_cast<std::size_t>(a);
      int lo = static_cast<int>(std::floor((p[k] - r - origin_[k]) / cell_[k]));
      int hi = static_cast<int>(std::floor((p[k] + r - origin_[k]) / cell_[k]));
      if (periodic_[k]) {
        if (hi - lo + 1 >= n_[k]) {
          lo = 0;
          hi = n_[k] - 1;
        }
      } else {
        lo = std::max(lo, 0);
        hi = std::min(hi, n_[k] - 1);
      }
      range[k] = {lo, hi};
    }
    const int x_lo = wrap(0, range[0][0]), x_span = range[0][1] - range[0][0];
    const int n_segments = x_lo + x_span < n_[0] ? 1 : 2;
    const std::array<std::array<int, 2>, 2> segments = {
        std::array<int, 2>{x_lo, std::min(x_lo + x_span, n_[0] - 1)},
        std::array<int, 2>{0, x_lo + x_span - n_[0]}};
    for (int iz = range[2][0]; iz <= range[2][1]; ++iz) {
      const int cz = wrap(2, iz);
      for (int iy = range[1][0]; iy <= range[1][1]; ++iy) {
        const auto row = static_cast<std::size_t>(flat(0, wrap(1, iy), cz));
        for (int s = 0; s < n_segments; ++s) {
          const auto end =
              start_[row + static_cast<std::size_t>(segments[static_cast<std::size_t>(s)][1]) + 1];
          for (auto m = start_[row + static_cast<std::size_t>(segments[static_cast<std::size_t>(s)][0])];
               m < end; ++m) {
            f(members_[static_cast<std::size_t>(m)]);
          }
        }
      }
    }
  }

 private:
  int coord(int a, double x) const {
    const auto k = static_cast<std::size_t>(a);
    return std::clamp(static_cast<int>(std::floor((x - origin_[k]) / cell_[k])), 0, n_[k] - 1);
  }
  // Query ranges stay within (-n, 2n): one conditional, no division.
  int wrap(int a, int c) const {
    const int n = n_[static_cast<std::size_t>(a)];
    return c < 0 ? c + n : (c >= n ? c - n : c);
  }
  std::int32_t flat(int cx, int cy, int cz) const { return (cz * n_[1] + cy) * n_[0] + cx; }

  std::array<int, 3> n_{1, 1, 1};
  std::array<double, 3> origin_{}, cell_{1, 1, 1};
  std::array<bool, 3> periodic_{};
  std::vector<std::int32_t> start_, members_;
};

}  // namespace

ContactResult compute_contacts(const io::Frame& frame, const ContactParams& params) {
  const auto& p = frame.particles;
  const auto& box = frame.box;
  const auto n = static_cast<std::int32_t>(p.size());
  for (const auto s : p.species) {
    if (s < 0 || s >= io::kNumSpecies)
      throw std::invalid_argument("species code " + std::to_string(s) + " out of range");
  }
  double eps_max = 0;
  for (const double e : params.gap_tolerances) {
    if (!(e >= 0)) throw std::invalid_argument("gap tolerances must be >= 0");
    eps_max = std::max(eps_max, e);
  }

  // Periodic coordinates wrapped into [lo, hi).
  std::array<std::vector<double>, 3> wrapped;
  const std::array<const std::vector<double>*, 3> raw = {&p.x, &p.y, &p.z};
  for (int a = 0; a < 3; ++a) {
    const auto k = static_cast<std::size_t>(a);
    wrapped[k] = *raw[k];
    if (box.periodic[k]) {
      const double len = box.length(a);
      for (auto& x : wrapped[k]) x -= len * std::floor((x - box.lo[k]) / len);
    }
  }
  const std::array<const double*, 3> pos = {wrapped[0].data(), wrapped[1].data(), wrapped[2].data()};

  double r_min = INFINITY, r_max = 0;
  for (const double r : p.radius) {
    r_min = std::min(r_min, r);
    r_max = std::max(r_max, r);
  }
  // Two size classes when the radii span more than 2.5x (bulk vs lubricant).
  const double r_split = (n > 0 && r_max > 2.5 * r_min) ? std::sqrt(r_min * r_max) : INFINITY;
  std::vector<std::int32_t> small, large;
  double r_small_max = 0;
  for (std::int32_t i = 0; i < n; ++i) {
    if (p.radius[static_cast<std::size_t>(i)] < r_split) {
      small.push_back(i);
      r_small_max = std::max(r_small_max, p.radius[static_cast<std::size_t>(i)]);
    } else {
      large.push_back(i);
    }
  }
  const double reach = 2 + eps_max;  // cutoff <= reach * r_max of the pair's classes
  for (int a = 0; a < 3; ++a) {
    if (box.periodic[static_cast<std::size_t>(a)] && reach * r_max >= 0.5 * box.length(a)) {
      throw std::invalid_argument("box length " + std::to_string(box.length(a)) + " along axis " +
                                  std::to_string(a) + " is below twice the contact cutoff " +
                                  std::to_string(reach * r_max) + ": minimum image is ambiguous");
    }
  }
  const double r_large_max = large.empty() ? 0 : r_max;
  const CellGrid small_grid(small, pos, box, std::max(reach * r_small_max, 1e-12));
  const CellGrid large_grid(large, pos, box, std::max(reach * r_large_max, 1e-12));
  std::vector<char> is_large(static_cast<std::size_t>(n), 0);
  for (const auto i : large) is_large[static_cast<std::size_t>(i)] = 1;

  const std::array<double, 3> length = {box.length(0), box.length(1), box.length(2)};
  const std::array<double, 3> half = {0.5 * length[0], 0.5 * length[1], 0.5 * length[2]};
  constexpr std::int32_t kChunk = 512;
  const std::int32_t n_chunks = (n + kChunk - 1) / kChunk;
  std::vector<PairList> chunk_pairs(static_cast<std::size_t>(n_chunks));
#pragma omp parallel for schedule(dynamic, 1)
  for (std::int32_t chunk = 0; chunk < n_chunks; ++chunk) {
    auto& out = chunk_pairs[static_cast<std::size_t>(chunk)];
    for (std::int32_t i = chunk * kChunk; i < std::min(n, (chunk + 1) * kChunk); ++i) {
      const auto ui = static_cast<std::size_t>(i);
      const std::array<double, 3> pi = {pos[0][ui], pos[1][ui], pos[2][ui]};
      const double ri = p.radius[ui];
      const auto test = [&](std::int32_t j) {
        const auto uj = static_cast<std::size_t>(j);
        const double rj = p.radius[uj];
        // Wrapped coordinates differ by less than one box length.
        const auto image = [&](int a, double d) {
          const auto k = static_cast<std::size_t>(a);
          if (!box.periodic[k]) return d;
          return d > half[k] ? d - length[k] : (d < -half[k] ? d + length[k] : d);
        };
        const double dx = image(0, pos[0][uj] - pi[0]);
        const double dy = image(1, pos[1][uj] - pi[1]);
        const double dz = image(2, pos[2][uj] - pi[2]);
        const double cut = ri + rj + eps_max * std::min(ri, rj);
        const double d2 = dx * dx + dy * dy + dz * dz;
        if (d2 >= cut * cut) return;
        const double gap = std::sqrt(d2) - ri - rj;
        if (gap >= eps_max * std::min(ri, rj)) return;
        out.i.push_back(i);
        out.j.push_back(j);
        out.gap.push_back(gap);
      };
      if (is_large[ui]) {
        large_grid.for_each_near(pi, ri * (1 + eps_max) + r_large_max, [&](std::int32_t j) {
          if (j > i) test(j);
        });
        small_grid.for_each_near(pi, ri + r_small_max * (1 + eps_max), test);
      } else {
        small_grid.for_each_near(pi, ri * (1 + eps_max) + r_small_max, [&](std::int32_t j) {
          if (j > i) test(j);
        });
      }
    }
  }

  ContactResult result;
  result.gap_tolerances = params.gap_tolerances;
  result.count_within.assign(params.gap_tolerances.size(), SpeciesPairCounts{});
  result.coordination.assign(static_cast<std::size_t>(n), {});
  std::size_t total = 0;
  for (const auto& c : chunk_pairs) total += c.size();
  auto& pairs = result.pairs;
  pairs.i.reserve(total);
  pairs.j.reserve(total);
  pairs.gap.reserve(total);
  for (const auto& c : chunk_pairs) {
    for (std::size_t k = 0; k < c.size(); ++k) {
      const auto i = static_cast<std::size_t>(c.i[k]), j = static_cast<std::size_t>(c.j[k]);
      // A large-small pair is found from the large side: keep i < j.
      pairs.i.push_back(static_cast<std::int32_t>(std::min(i, j)));
      pairs.j.push_back(static_cast<std::int32_t>(std::max(i, j)));
      pairs.gap.push_back(c.gap[k]);
      const auto si = static_cast<std::size_t>(p.species[i]), sj = static_cast<std::size_t>(p.species[j]);
      const double scale = std::min(p.radius[i], p.radius[j]);
      for (std::size_t e = 0; e < params.gap_tolerances.size(); ++e) {
        if (c.gap[k] < params.gap_tolerances[e] * scale)
          ++result.count_within[e][std::min(si, sj)][std::max(si, sj)];
      }
      if (c.gap[k] < 0) {
        ++result.count[std::min(si, sj)][std::max(si, sj)];
        ++result.coordination[i][sj];
        ++result.coordination[j][si];
      }
    }
  }
  const auto symmetrize = [](SpeciesPairCounts& m) {
    for (std::size_t a = 0; a < m.size(); ++a) {
      for (std::size_t b = 0; b < a; ++b) m[a][b] = m[b][a];
    }
  };
  symmetrize(result.count);
  for (auto& m : result.count_within) symmetrize(m);
  return result;
}

}  // namespace powderflow::analysis
