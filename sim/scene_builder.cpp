#include "sim/scene_builder.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "sim/contact_law.h"
#include "sim/random.h"
#include "sim/space_filling_curve.h"
#include "sim/timestep.h"

namespace powderflow::sim {
namespace {

double sphere_mass(double diameter, double density) {
  return density * std::numbers::pi / 6.0 * diameter * diameter * diameter;
}

// Diameters d (1 + p U(-1, 1)) or d (1 + p N(0, 1)) cut at io::kGaussianCutSigmas; the scene keeps
// the cut's smallest diameter positive.
double draw_diameter(const io::SpeciesSpec& spec, Random& rng) {
  if (spec.distribution == io::SizeDistribution::kUniform) {
    return spec.diameter * (1.0 + spec.polydispersity * (2.0 * rng.uniform() - 1.0));
  }
  for (;;) {
    const double z = rng.normal();
    if (std::abs(z) <= io::kGaussianCutSigmas) return spec.diameter * (1.0 + spec.polydispersity * z);
  }
}

// Overlap queries against placed spheres (x, y periodic; z open), one grid per
// size class so small spheres are not tested against bulk-sized cells.
class PlacementGrid {
 public:
  PlacementGrid(double lx, double ly, double height, double cell) : lx_(lx), ly_(ly) {
    n_[0] = std::max(1, static_cast<int>(std::floor(lx / cell)));
    n_[1] = std::max(1, static_cast<int>(std::floor(ly / cell)));
    n_[2] = std::max(1, static_cast<int>(std::floor(height / cell)));
    w_[0] = lx / n_[0];
    w_[1] = ly / n_[1];
    w_[2] = std::max(height / n_[2], cell);
    cells_.resize(static_cast<std::size_t>(n_[0]) * n_[1] * n_[2]);
  }

  void insert(double x, double y, double z, double r) {
    const auto k = xs_.size();
    xs_.push_back(x);
    ys_.push_back(y);
    zs_.push_back(z);
    rs_.push_back(r);
    r_max_ = std::max(r_max_, r);
    cells_[cell(index(0, x), index(1, y), index(2, z))].push_back(static_cast<std::uint32_t>(k));
  }

  // True if a sphere (x, y, z, r) overlaps no stored sphere other than `skip`.
  bool free(double x, double y, double z, double r, std::int64_t skip = -1) const {
    const double reach = r + r_max_;
    const double p[3] = {x, y, z};
    int k0[3], count[3];
    for (int a = 0; a < 3; ++a) {
      int lo = static_cast<int>(std::floor((p[a] - reach) / w_[a]));
      int hi = static_cast<int>(std::floor((p[a] + reach) / w_[a]));
      if (a == 2) {
        lo = std::clamp(lo, 0, n_[2] - 1);
        hi = std::clamp(hi, 0, n_[2] - 1);
        k0[a] = lo;
        count[a] = hi - lo + 1;
      } else {
        k0[a] = lo;
        count[a] = std::min(hi - lo + 1, n_[a]);
      }
    }
    for (int dz = 0; dz < count[2]; ++dz) {
      for (int dy = 0; dy < count[1]; ++dy) {
        for (int dx = 0; dx < count[0]; ++dx) {
          const auto& c = cells_[cell(wrap(0, k0[0] + dx), wrap(1, k0[1] + dy), k0[2] + dz)];
          for (auto k : c) {
            if (static_cast<std::int64_t>(k) == skip) continue;
            const double ddx = periodic(x - xs_[k], lx_), ddy = periodic(y - ys_[k], ly_);
            const double ddz = z - zs_[k];
            const double rsum = r + rs_[k];
            if (ddx * ddx + ddy * ddy + ddz * ddz < rsum * rsum) return false;
          }
        }
      }
    }
    return true;
  }

 private:
  static double periodic(double d, double length) {
    if (d > 0.5 * length) return d - length;
    if (d < -0.5 * length) return d + length;
    return d;
  }
  int index(int a, double c) const {
    return std::clamp(static_cast<int>(std::floor(c / w_[a])), 0, n_[a] - 1);
  }
  int wrap(int a, int k) const {
    k %= n_[a];
    return k < 0 ? k + n_[a] : k;
  }
  std::size_t cell(int cx, int cy, int cz) const {
    return (static_cast<std::size_t>(cz) * n_[1] + cy) * n_[0] + cx;
  }

  double lx_, ly_;
  int n_[3];
  double w_[3];
  double r_max_ = 0.0;
  std::vector<std::vector<std::uint32_t>> cells_;
  std::vector<double> xs_, ys_, zs_, rs_;
};

void push(io::ParticleArrays& a, std::int32_t species, double radius, double mass, double x, double y,
          double z) {
  a.id.push_back(static_cast<std::int64_t>(a.id.size()));
  a.species.push_back(species);
  a.radius.push_back(radius);
  a.mass.push_back(mass);
  a.x.push_back(x);
  a.y.push_back(y);
  a.z.push_back(z);
  for (auto* v : {&a.vx, &a.vy, &a.vz, &a.wx, &a.wy, &a.wz}) v->push_back(0.0);
}

// Lubricant is created host by host and then in free space; the engine's
// neighbour loops read partners by storage index, so lubricant stored along a
// space-filling curve shares cache lines with its neighbours (and its host's
// other guests). Ids follow the new order, so storage order stays id order.
void order_lubricant_along_curve(io::ParticleArrays& a, double cell) {
  std::size_t first = 0;
  while (first < a.size() && a.species[first] != io::kLubricant) ++first;
  const std::size_t n = a.size() - first;
  if (n < 2) return;
  std::vector<std::pair<std::uint64_t, std::size_t>> keys(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = first + k;
    keys[k] = {morton_key(a.x[i], a.y[i], a.z[i], cell), i};
  }
  std::sort(keys.begin(), keys.end());  // (key, index): a total order, deterministic
  auto permute = [&](auto& v) {
    auto old = v;
    for (std::size_t k = 0; k < n; ++k) v[first + k] = old[keys[k].second];
  };
  permute(a.species);
  permute(a.radius);
  permute(a.mass);
  for (auto* v : {&a.x, &a.y, &a.z, &a.vx, &a.vy, &a.vz, &a.wx, &a.wy, &a.wz}) permute(*v);
}

int whole_multiple(double length, double pitch, const char* key) {
  const double ratio = length / pitch;
  const long n = std::lround(ratio);
  if (n < 1 || std::abs(ratio - static_cast<double>(n)) > 1e-9 * ratio) {
    std::ostringstream msg;
    msg << "box." << key << " = " << length << " is not a whole multiple of bed.spacing = " << pitch
        << ": the periodic bed lattice would not close (use e.g. " << key << " = " << std::max(1L, n) * pitch
        << ")";
    throw std::invalid_argument(msg.str());
  }
  return static_cast<int>(n);
}

}  // namespace

BedLattice bed_lattice(const io::Scene& scene) {
  if (!(scene.bed_spacing > 0.0) || !(scene.bed_diameter > 0.0)) {
    throw std::invalid_argument("bed.spacing and bed.diameter must be > 0");
  }
  if (scene.bed_spacing < scene.bed_diameter * (1.0 - 1e-12)) {
    throw std::invalid_argument("bed.spacing must be >= bed.diameter: bed spheres may not overlap");
  }
  BedLattice bed;
  bed.nx = whole_multiple(scene.length_x, scene.bed_spacing, "length_x");
  bed.ny = whole_multiple(scene.length_y, scene.bed_spacing, "length_y");
  bed.pitch = scene.bed_spacing;
  bed.radius = 0.5 * scene.bed_diameter;
  return bed;
}

io::Frame build_chute(const io::Scene& scene, FillReport* report) {
  const BedLattice bed = bed_lattice(scene);
  const double lx = scene.length_x, ly = scene.length_y;
  Random rng(scene.seed);
  io::Frame frame;
  io::ParticleArrays& a = frame.particles;

  const double bed_mass = sphere_mass(scene.bed_diameter, scene.bulk.density);
  for (int j = 0; j < bed.ny; ++j) {
    for (int i = 0; i < bed.nx; ++i) {
      push(a, io::kBed, bed.radius, bed_mass, (i + 0.5) * bed.pitch, (j + 0.5) * bed.pitch, 0.0);
    }
  }

  std::vector<double> bulk_d(static_cast<std::size_t>(scene.bulk.count));
  for (auto& d : bulk_d) d = draw_diameter(scene.bulk, rng);
  std::vector<double> lub_d(static_cast<std::size_t>(scene.lubricant.count));
  for (auto& d : lub_d) d = draw_diameter(scene.lubricant, rng);
  const double d_max = bulk_d.empty() ? 0.0 : *std::max_element(bulk_d.begin(), bulk_d.end());
  const double l_max = lub_d.empty() ? 0.0 : *std::max_element(lub_d.begin(), lub_d.end());

  // Staggered (body-centred) lattice: layer A has nx x ny sites at
  // ((i + 1/2) ax, (j + 1/2) ay), layer B (nx - 1) x ny at (i ax, j ay), so every
  // site clears the side walls at x = 0 and Lx by a sphere radius.
  constexpr double kGap = 1.02;  // 2 % clearance between lattice neighbours
  const double site = d_max * kGap;
  const int nx = static_cast<int>(std::floor(lx / site)), ny = static_cast<int>(std::floor(ly / site));
  if (!bulk_d.empty() && (nx < 1 || ny < 1)) {
    throw std::invalid_argument("box is narrower than the largest bulk diameter " + std::to_string(d_max));
  }
  const double ax = nx > 0 ? lx / nx : lx, ay = ny > 0 ? ly / ny : ly;
  double layer = std::max(std::sqrt(std::max(site * site - 0.25 * (ax * ax + ay * ay), 0.0)), 0.5 * site);
  // Lubricant that will not find room on bulk surfaces is scattered between
  // the layers: make room for it at a loose packing fraction.
  const double lub_volume =
      std::numbers::pi / 6.0 * scene.lubricant.diameter * scene.lubricant.diameter * scene.lubricant.diameter;
  double free_lubricant = static_cast<double>(lub_d.size());
  if (scene.lubricant_placement == io::LubricantPlacement::kAttached && !lub_d.empty()) {
    // Random attachment readily covers ~30 % of a host (4 (R/r)^2 discs cover it fully).
    const double per_host =
        0.3 * 4.0 * std::pow((0.5 * scene.bulk.diameter + 0.5 * l_max) / (0.5 * l_max), 2);
    free_lubricant = std::max(0.0, free_lubricant - per_host * static_cast<double>(bulk_d.size()));
  }
  const int per_layer_a = nx * ny, per_layer_b = std::max(nx - 1, 0) * ny;
  const double layers_est =
      bulk_d.empty() ? 0.0 : std::ceil(2.0 * bulk_d.size() / std::max(per_layer_a + per_layer_b, 1));
  if (free_lubricant > 0.0 && layers_est > 0.0) {
    constexpr double kLoosePacking = 0.2;
    layer += free_lubricant * lub_volume / (kLoosePacking * lx * ly * layers_est);
  }
  const double z0 = bed.radius + 0.5 * d_max * kGap + 2.0 * l_max;
  const std::size_t bulk_first = a.size();
  std::size_t placed = 0;
  for (int k = 0; placed < bulk_d.size(); ++k) {
    const bool b = k % 2 == 1;
    const double z = z0 + k * layer;
    for (int j = 0; j < ny && placed < bulk_d.size(); ++j) {
      for (int i = b ? 1 : 0; i < nx && placed < bulk_d.size(); ++i) {
        const double x = b ? i * ax : (i + 0.5) * ax;
        const double y = b ? j * ay : (j + 0.5) * ay;
        // Jitter within the slack a smaller sphere leaves.
        const double d = bulk_d[placed];
        const double slack = 0.5 * (site - d) / std::sqrt(3.0);
        const double jx = slack * (2.0 * rng.uniform() - 1.0);
        const double jy = slack * (2.0 * rng.uniform() - 1.0);
        const double jz = slack * (2.0 * rng.uniform() - 1.0);
        double yy = y + jy;
        if (yy < 0.0) yy += ly;
        if (yy >= ly) yy -= ly;
        push(a, io::kBulk, 0.5 * d, sphere_mass(d, scene.bulk.density), x + jx, yy, z + jz);
        ++placed;
      }
    }
  }
  double top = bed.radius;
  for (std::size_t i = 0; i < a.size(); ++i) top = std::max(top, a.z[i] + a.radius[i]);
  const double height = top + 2.0 * l_max + 1.0;

  FillReport fill;
  if (!lub_d.empty()) {
    PlacementGrid big(lx, ly, height, std::max(d_max, scene.bed_diameter));
    PlacementGrid small(lx, ly, height, std::max(2.0 * l_max, 1e-3));
    for (std::size_t i = 0; i < a.size(); ++i) big.insert(a.x[i], a.y[i], a.z[i], a.radius[i]);
    const double bed_top = bed.radius;
    const PairLaw law = make_pair_law(scene, io::kBulk, io::kLubricant);
    const auto acceptable = [&](double x, double y, double z, double r, std::int64_t host) {
      if (x < r || x > lx - r || z < r) return false;  // side walls and backing wall
      return big.free(x, y, z, r, host) && small.free(x, y, z, r);
    };
    const std::size_t hosts = bulk_d.size();
    for (std::size_t k = 0; k < lub_d.size(); ++k) {
      const double r = 0.5 * lub_d[k];
      const double mass = sphere_mass(lub_d[k], scene.lubricant.density);
      bool done = false;
      if (scene.lubricant_placement == io::LubricantPlacement::kAttached && hosts > 0) {
        constexpr int kTries = 40;
        for (int t = 0; t < kTries && !done; ++t) {
          const std::size_t h = bulk_first + rng.index(hosts);
          const double rh = a.radius[h];
          double delta = sjkr_equilibrium_overlap(law, rh, r);
          if (!std::isfinite(delta) || delta >= r) delta = 0.0;
          const double cz = 2.0 * rng.uniform() - 1.0, phi = 2.0 * std::numbers::pi * rng.uniform();
          const double s = std::sqrt(1.0 - cz * cz), dist = rh + r - delta;
          const double x = a.x[h] + dist * s * std::cos(phi);
          double y = a.y[h] + dist * s * std::sin(phi);
          const double z = a.z[h] + dist * cz;
          if (y < 0.0) y += ly;
          if (y >= ly) y -= ly;
          if (acceptable(x, y, z, r, static_cast<std::int64_t>(h))) {
            push(a, io::kLubricant, r, mass, x, y, z);
            small.insert(x, y, z, r);
            ++fill.lubricant_attached;
            done = true;
          }
        }
      }
      constexpr int kRandomTries = 100000;
      for (int t = 0; t < kRandomTries && !done; ++t) {
        const double x = r + (lx - 2.0 * r) * rng.uniform();
        const double y = ly * rng.uniform();
        const double z = bed_top + r + (top - bed_top - r) * rng.uniform();
        if (acceptable(x, y, z, r, -1)) {
          push(a, io::kLubricant, r, mass, x, y, z);
          small.insert(x, y, z, r);
          done = true;
        }
      }
      if (!done) {
        std::ostringstream msg;
        msg << "filling: no free space left for lubricant particle " << k + 1 << " of " << lub_d.size()
            << " (number_ratio " << scene.number_ratio
            << " is more than the box holds; raise box.length_x/length_y or bulk.count)";
        throw std::runtime_error(msg.str());
      }
    }
  }
  order_lubricant_along_curve(a, 2.0 * scene.lubricant.diameter);
  for (std::size_t i = 0; i < a.size(); ++i) top = std::max(top, a.z[i] + a.radius[i]);

  frame.box.lo = {0.0, 0.0, 0.0};
  frame.box.hi = {lx, ly, top};
  frame.box.periodic = {true, true, false};
  frame.step = 0;
  frame.time = 0.0;
  fill.bed = bed.count();
  fill.bulk = bulk_d.size();
  fill.lubricant = lub_d.size();
  fill.top = top;
  if (report) *report = fill;
  return frame;
}

}  // namespace powderflow::sim
