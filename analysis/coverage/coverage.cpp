#include "analysis/coverage/coverage.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <stdexcept>
#include <utility>

namespace powderflow::analysis {

namespace {

using V3 = std::array<double, 3>;
constexpr double kPi = std::numbers::pi;
// Angles and cosines closer than this to a degenerate configuration send the
// particle to the sampling fallback.
constexpr double kDegenerate = 1e-9;

double dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
V3 cross(const V3& a, const V3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
V3 normalized(const V3& a) {
  const double n = std::sqrt(dot(a, a));
  return {a[0] / n, a[1] / n, a[2] / n};
}

class UnionFind {
 public:
  explicit UnionFind(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0); }
  std::size_t find(std::size_t a) {
    while (parent_[a] != a) a = parent_[a] = parent_[parent_[a]];
    return a;
  }
  void unite(std::size_t a, std::size_t b) { parent_[find(a)] = find(b); }

 private:
  std::vector<std::size_t> parent_;
};

struct Vertex {
  V3 p;
  int out_circle = -1, in_circle = -1;  // circles of the leaving / arriving boundary arc
  int next = -1;                        // next vertex along the boundary
};

constexpr CapUnion kDegenerateUnion{std::numeric_limits<double>::quiet_NaN(), true};

}  // namespace

CapUnion cap_union_exact(const std::vector<Cap>& caps) {
  const std::size_t k = caps.size();
  if (k == 0) return {0.0, false};
  std::vector<double> cos_a(k), sin_a(k);
  double alpha_max = 0;
  for (std::size_t a = 0; a < k; ++a) {
    if (!(caps[a].angle > 0 && caps[a].angle <= kPi / 2)) {
      throw std::invalid_argument("cap half-angle must be in (0, pi/2]");
    }
    cos_a[a] = std::cos(caps[a].angle);
    sin_a[a] = std::sin(caps[a].angle);
    alpha_max = std::max(alpha_max, caps[a].angle);
  }

  // 1. Classify pairs (sweep in z: two axes closer than 2 alpha_max differ
  //    by at most the chord 2 sin(alpha_max) in z).
  std::vector<std::size_t> order(k);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return caps[a].axis[2] < caps[b].axis[2]; });
  const double z_span = 2 * std::sin(alpha_max) + kDegenerate;
  std::vector<char> removed(k, 0);
  std::vector<std::pair<std::size_t, std::size_t>> crossing;
  for (std::size_t p = 0; p < k; ++p) {
    const auto a = order[p];
    for (std::size_t q = p + 1; q < k; ++q) {
      const auto b = order[q];
      if (caps[b].axis[2] - caps[a].axis[2] > z_span) break;
      const double cos_theta = dot(caps[a].axis, caps[b].axis);
      // Clearly disjoint (theta well beyond alpha_a + alpha_b): skip the acos.
      if (cos_theta < cos_a[a] * cos_a[b] - sin_a[a] * sin_a[b] - 1e-6) continue;
      const double theta = std::acos(std::clamp(cos_theta, -1.0, 1.0));
      const double sum = caps[a].angle + caps[b].angle;
      const double diff = caps[a].angle - caps[b].angle;
      if (theta >= sum + kDegenerate) continue;                          // disjoint
      if (std::abs(theta - sum) < kDegenerate) return kDegenerateUnion;  // touching circles
      if (theta <= -diff - kDegenerate) {                                // a inside b
        removed[a] = 1;
        continue;
      }
      if (theta <= diff - kDegenerate) {  // b inside a
        removed[b] = 1;
        continue;
      }
      if (std::abs(theta - std::abs(diff)) < kDegenerate) return kDegenerateUnion;  // internally tangent
      crossing.emplace_back(a, b);
    }
  }

  // 2. Neighbours (active caps whose circles cross) and connected components.
  std::vector<std::vector<std::size_t>> neighbours(k);
  UnionFind components(k);
  std::vector<std::pair<std::size_t, std::size_t>> active_pairs;
  for (const auto& [a, b] : crossing) {
    if (removed[a] || removed[b]) continue;
    neighbours[a].push_back(b);
    neighbours[b].push_back(a);
    components.unite(a, b);
    active_pairs.emplace_back(a, b);
  }
  int n_components = 0;
  for (std::size_t a = 0; a < k; ++a) {
    if (!removed[a] && components.find(a) == a) ++n_components;
  }
  // +1 covered by another neighbour of `a`, 0 exposed, -1 degenerate.
  const auto covered = [&](const V3& point, std::size_t a, std::size_t skip) {
    for (const auto c : neighbours[a]) {
      if (c == skip) continue;
      const double d = dot(point, caps[c].axis) - cos_a[c];
      if (std::abs(d) <= kDegenerate) return -1;
      if (d > 0) return 1;
    }
    return 0;
  };

  // 3. Boundary vertices: circle crossings not inside a third cap.
  std::vector<Vertex> vertices;
  std::vector<std::vector<std::pair<double, int>>> on_circle(k);  // (pseudo-azimuth, vertex)
  std::vector<std::array<V3, 2>> basis(k);
  for (std::size_t a = 0; a < k; ++a) {
    const V3& u = caps[a].axis;
    const V3 helper = std::abs(u[0]) < 0.6 ? V3{1, 0, 0} : V3{0, 1, 0};
    basis[a][0] = normalized(cross(u, helper));
    basis[a][1] = cross(u, basis[a][0]);
  }
  // Orders points on circle a like their azimuth about the axis, without
  // atan2: the "diamond angle" in [0, 4), monotone in the azimuth.
  const auto pseudo_azimuth = [&](std::size_t a, const V3& point) {
    const double x = dot(point, basis[a][0]), y = dot(point, basis[a][1]);
    const double d = std::abs(x) + std::abs(y);
    if (y >= 0) return x >= 0 ? y / d : 1 - x / d;
    return x < 0 ? 2 - y / d : 3 + x / d;
  };
  for (const auto& [a, b] : active_pairs) {
    const V3 &ua = caps[a].axis, &ub = caps[b].axis;
    const double g = dot(ua, ub);
    const double s2 = 1 - g * g;
    const double x = (cos_a[a] - cos_a[b] * g) / s2, y = (cos_a[b] - cos_a[a] * g) / s2;
    const double h2 = (1 - (x * x + y * y + 2 * x * y * g)) / s2;
    if (!(h2 > 0)) return kDegenerateUnion;
    const double h = std::sqrt(h2);
    const V3 w = cross(ua, ub);
    for (const double sign : {1.0, -1.0}) {
      V3 point;
      for (int c = 0; c < 3; ++c) point[c] = x * ua[c] + y * ub[c] + sign * h * w[c];
      point = normalized(point);
      int state = covered(point, a, b);
      if (state == 0) state = covered(point, b, a);
      if (state < 0) return kDegenerateUnion;
      if (state > 0) continue;
      const int v = static_cast<int>(vertices.size());
      vertices.push_back({point});
      on_circle[a].emplace_back(pseudo_azimuth(a, point), v);
      on_circle[b].emplace_back(pseudo_azimuth(b, point), v);
    }
  }

  // 4. Exposed arcs, walked with the union on the left (increasing azimuth
  //    about the cap axis), and their geodesic curvature integral cos(alpha) dphi.
  int n_loops = 0;
  double curvature = 0;
  for (std::size_t a = 0; a < k; ++a) {
    if (removed[a]) continue;
    auto& list = on_circle[a];
    // The point of circle a in the in-plane direction (x, y) of its basis.
    const auto point_at = [&](double x, double y) {
      V3 point;
      for (int c = 0; c < 3; ++c) {
        point[c] = cos_a[a] * caps[a].axis[c] + sin_a[a] * (x * basis[a][0][c] + y * basis[a][1][c]);
      }
      return point;
    };
    if (list.empty()) {
      const int state = covered(point_at(1.0, 0.0), a, a);
      if (state < 0) return kDegenerateUnion;
      if (state == 0) {
        ++n_loops;
        curvature += 2 * kPi * cos_a[a];
      }
      continue;
    }
    if (list.size() % 2 != 0) return kDegenerateUnion;
    std::sort(list.begin(), list.end());
    const auto in_plane = [&](int v) {
      const V3& point = vertices[static_cast<std::size_t>(v)].p;
      const double x = dot(point, basis[a][0]), y = dot(point, basis[a][1]);
      const double n = std::hypot(x, y);
      return std::array<double, 2>{x / n, y / n};
    };
    for (std::size_t m = 0; m < list.size(); ++m) {
      const int v0 = list[m].second, v1 = list[(m + 1) % list.size()].second;
      const auto q0 = in_plane(v0), q1 = in_plane(v1);
      // sin and cos of the azimuth span from v0 to v1 (counter-clockwise).
      const double sin_span = q0[0] * q1[1] - q0[1] * q1[0], cos_span = q0[0] * q1[0] + q0[1] * q1[1];
      if (cos_span > 0 && std::abs(sin_span) < kDegenerate) return kDegenerateUnion;  // coinciding vertices
      // Arc midpoint: along the bisector (span < pi), opposite it (span > pi),
      // or perpendicular to q0 (span = pi).
      std::array<double, 2> mid = {q0[0] + q1[0], q0[1] + q1[1]};
      const double norm = std::hypot(mid[0], mid[1]);
      if (norm > 1e-6) {
        const double sign = sin_span >= 0 ? 1.0 : -1.0;
        mid = {sign * mid[0] / norm, sign * mid[1] / norm};
      } else {
        mid = {-q0[1], q0[0]};
      }
      const int state = covered(point_at(mid[0], mid[1]), a, a);
      if (state < 0) return kDegenerateUnion;
      if (state > 0) continue;
      double span = std::atan2(sin_span, cos_span);
      if (span <= 0) span += 2 * kPi;
      curvature += cos_a[a] * span;
      auto& from = vertices[static_cast<std::size_t>(v0)];
      auto& to = vertices[static_cast<std::size_t>(v1)];
      if (from.out_circle >= 0 || to.in_circle >= 0) return kDegenerateUnion;
      from.out_circle = static_cast<int>(a);
      from.next = v1;
      to.in_circle = static_cast<int>(a);
    }
  }

  // 5. Turning angles at the vertices, and the closed boundary loops.
  double turning = 0;
  for (const auto& v : vertices) {
    if (v.out_circle < 0 || v.in_circle < 0) return kDegenerateUnion;
    const V3 t_in = normalized(cross(caps[static_cast<std::size_t>(v.in_circle)].axis, v.p));
    const V3 t_out = normalized(cross(caps[static_cast<std::size_t>(v.out_circle)].axis, v.p));
    turning += std::atan2(dot(v.p, cross(t_in, t_out)), dot(t_in, t_out));
  }
  std::vector<char> seen(vertices.size(), 0);
  for (std::size_t v = 0; v < vertices.size(); ++v) {
    if (seen[v]) continue;
    ++n_loops;
    for (auto w = v; !seen[w]; w = static_cast<std::size_t>(vertices[w].next)) seen[w] = 1;
  }

  // 6. Gauss-Bonnet: area + curvature + turning = 2 pi chi, chi = 2 components - loops.
  const double area = 2 * kPi * (2 * n_components - n_loops) - curvature - turning;
  const double fraction = area / (4 * kPi);
  if (fraction < -1e-9 || fraction > 1 + 1e-9) return kDegenerateUnion;
  return {std::clamp(fraction, 0.0, 1.0), false};
}

SpherePoints::SpherePoints(int n) {
  if (n < 1) throw std::invalid_argument("SpherePoints needs n >= 1");
  const double golden = kPi * (3 - std::sqrt(5.0));
  x_.resize(static_cast<std::size_t>(n));
  y_.resize(static_cast<std::size_t>(n));
  z_.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double z = 1 - (2.0 * i + 1) / n;
    const double rho = std::sqrt(std::max(0.0, 1 - z * z));
    const auto k = static_cast<std::size_t>(i);
    x_[k] = rho * std::cos(golden * i);
    y_[k] = rho * std::sin(golden * i);
    z_[k] = z;
  }
}

double cap_union_sampled(const std::vector<Cap>& caps, const SpherePoints& points) {
  const int n = points.size();
  std::vector<char> hit(static_cast<std::size_t>(n), 0);
  for (const auto& cap : caps) {
    // Only points in the cap's z band can be inside: z_k is linear in k.
    const double polar = std::acos(std::clamp(cap.axis[2], -1.0, 1.0));
    const double z_hi = std::cos(std::max(0.0, polar - cap.angle));
    const double z_lo = std::cos(std::min(kPi, polar + cap.angle));
    const int k_lo = std::max(0, static_cast<int>(std::floor((n * (1 - z_hi) - 1) / 2)));
    const int k_hi = std::min(n - 1, static_cast<int>(std::ceil((n * (1 - z_lo) - 1) / 2)));
    const double c = std::cos(cap.angle);
    for (int i = k_lo; i <= k_hi; ++i) {
      const auto s = static_cast<std::size_t>(i);
      if (points.x()[s] * cap.axis[0] + points.y()[s] * cap.axis[1] + points.z()[s] * cap.axis[2] >= c)
        hit[s] = 1;
    }
  }
  return static_cast<double>(std::count(hit.begin(), hit.end(), 1)) / n;
}

CoverageResult compute_coverage(const io::Frame& frame, const ContactResult& contacts,
                                const CoverageParams& params) {
  const auto& p = frame.particles;
  const auto& box = frame.box;
  double reach = 0;
  for (const double e : contacts.gap_tolerances) reach = std::max(reach, e);
  if (params.contact_tolerance > reach) {
    throw std::invalid_argument(
        "coverage contact tolerance exceeds the contact pair list's largest gap tolerance");
  }
  if (params.histogram_bins < 1) throw std::invalid_argument("coverage histogram needs at least one bin");

  CoverageResult result;
  std::vector<std::int32_t> slot(p.size(), -1);
  for (std::size_t k = 0; k < p.size(); ++k) {
    if (p.species[k] == io::kBulk) {
      slot[k] = static_cast<std::int32_t>(result.particle.size());
      result.particle.push_back(static_cast<std::int32_t>(k));
    }
  }
  const std::size_t n_bulk = result.particle.size();

  // Coating lubricant per bulk particle, CSR.
  std::vector<std::int32_t> start(n_bulk + 1, 0);
  std::vector<std::pair<std::int32_t, std::int32_t>> coat;  // (bulk slot, lubricant index)
  for (std::size_t m = 0; m < contacts.pairs.size(); ++m) {
    auto i = static_cast<std::size_t>(contacts.pairs.i[m]), j = static_cast<std::size_t>(contacts.pairs.j[m]);
    if (p.species[i] == io::kLubricant && p.species[j] == io::kBulk) std::swap(i, j);
    if (p.species[i] != io::kBulk || p.species[j] != io::kLubricant) continue;
    if (!(contacts.pairs.gap[m] < params.contact_tolerance * p.radius[j])) continue;
    coat.emplace_back(slot[i], static_cast<std::int32_t>(j));
    ++start[static_cast<std::size_t>(slot[i]) + 1];
  }
  for (std::size_t s = 0; s < n_bulk; ++s) start[s + 1] += start[s];
  std::vector<std::int32_t> coat_of(coat.size());
  {
    std::vector<std::int32_t> fill(start.begin(), start.end() - 1);
    for (const auto& [s, j] : coat)
      coat_of[static_cast<std::size_t>(fill[static_cast<std::size_t>(s)]++)] = j;
  }

  result.coverage.assign(n_bulk, 0.0);
  result.n_caps.assign(n_bulk, 0);
  const SpherePoints sampled_points(params.method == CoverageMethod::kSampled ? params.samples : 1);
  std::vector<std::vector<Cap>> degenerate;  // caps of the particles sent to the fallback
  std::vector<std::size_t> degenerate_slot;
#pragma omp parallel
  {
    std::vector<Cap> caps;
#pragma omp for schedule(dynamic, 4)
    for (std::size_t s = 0; s < n_bulk; ++s) {
      const auto i = static_cast<std::size_t>(result.particle[s]);
      caps.clear();
      for (auto m = start[s]; m < start[s + 1]; ++m) {
        const auto j = static_cast<std::size_t>(coat_of[static_cast<std::size_t>(m)]);
        const V3 d = {minimum_image(p.x[j] - p.x[i], box.length(0), box.periodic[0]),
                      minimum_image(p.y[j] - p.y[i], box.length(1), box.periodic[1]),
                      minimum_image(p.z[j] - p.z[i], box.length(2), box.periodic[2])};
        const double dist = std::sqrt(dot(d, d));
        if (!(dist > 0)) continue;  // concentric: no direction, no shadow
        caps.push_back(
            {{d[0] / dist, d[1] / dist, d[2] / dist}, std::asin(std::min(1.0, p.radius[j] / dist))});
      }
      result.n_caps[s] = static_cast<std::int32_t>(caps.size());
      if (params.method == CoverageMethod::kSampled) {
        result.coverage[s] = cap_union_sampled(caps, sampled_points);
        continue;
      }
      const CapUnion exact = cap_union_exact(caps);
      if (!exact.degenerate) {
        result.coverage[s] = exact.fraction;
        continue;
      }
#pragma omp critical(coverage_degenerate)
      {
        degenerate.push_back(caps);
        degenerate_slot.push_back(s);
      }
    }
  }
  if (!degenerate.empty()) {
    const SpherePoints fallback_points(params.fallback_samples);
    for (std::size_t d = 0; d < degenerate.size(); ++d) {
      result.coverage[degenerate_slot[d]] = cap_union_sampled(degenerate[d], fallback_points);
    }
  }
  const auto fallbacks = static_cast<std::int64_t>(degenerate.size());
  result.fallbacks = fallbacks;

  result.histogram.assign(static_cast<std::size_t>(params.histogram_bins), 0.0);
  if (n_bulk > 0) {
    double sum = 0, sum2 = 0;
    for (const double c : result.coverage) {
      sum += c;
      sum2 += c * c;
      result.fraction_above_half += c > 0.5;
      result.fraction_above_90 += c > 0.9;
      const int bin = std::min(params.histogram_bins - 1, static_cast<int>(c * params.histogram_bins));
      result.histogram[static_cast<std::size_t>(bin)] += 1;
    }
    const double n = static_cast<double>(n_bulk);
    result.mean = sum / n;
    result.std = std::sqrt(std::max(0.0, sum2 / n - result.mean * result.mean));
    result.fraction_above_half /= n;
    result.fraction_above_90 /= n;
    for (auto& h : result.histogram) h /= n;
  }
  for (std::size_t k = 0; k < p.size(); ++k) {
    if (p.species[k] == io::kLubricant && contacts.coordination[k][io::kBulk] == 0) ++result.free_lubricant;
  }
  return result;
}

}  // namespace powderflow::analysis
