// Coating coverage of bulk particles by lubricant (docs/analysis.md §Coverage;
// dem-anchors §8.1).
//
// A lubricant sphere j in contact with bulk sphere i (centre distance D)
// shadows the cap of i's surface seen from i's centre within the half-angle
// alpha = arcsin(min(1, r_j / D)) of the direction to j. The coverage of i is
// the area of the union of its caps over 4 pi (overlapping caps count once).
//
// The union is computed exactly with Gauss-Bonnet on the unit sphere. Within
// 1e-9 rad of a degenerate configuration (tangent or coincident circles,
// three boundary circles through one point) the exact method is not used and
// the stated fallback, Fibonacci sampling with CoverageParams::fallback_samples
// points, gives the value; CoverageResult::fallbacks counts those particles.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "analysis/contacts/contacts.h"
#include "io/frame.h"

namespace powderflow::analysis {

struct Cap {
  std::array<double, 3> axis;  // unit vector
  double angle;                // half-angle, rad, in (0, pi/2]
};

struct CapUnion {
  double fraction;  // union area / (4 pi); NaN when degenerate
  bool degenerate;
};

// Exact area of the union of caps on the unit sphere, as a fraction of 4 pi.
CapUnion cap_union_exact(const std::vector<Cap>& caps);

// A quasi-uniform set of n points on the unit sphere (Fibonacci lattice,
// z_k = 1 - (2k + 1)/n, azimuth k * golden angle).
class SpherePoints {
 public:
  explicit SpherePoints(int n);
  int size() const { return static_cast<int>(z_.size()); }
  const std::vector<double>& x() const { return x_; }
  const std::vector<double>& y() const { return y_; }
  const std::vector<double>& z() const { return z_; }

 private:
  std::vector<double> x_, y_, z_;
};

// Fraction of the points inside at least one cap (closed caps).
double cap_union_sampled(const std::vector<Cap>& caps, const SpherePoints& points);

enum class CoverageMethod { kExact, kSampled };

struct CoverageParams {
  CoverageMethod method = CoverageMethod::kExact;
  int samples = 16384;           // points of the sampled method
  int fallback_samples = 65536;  // points of the exact method's fallback
  // A lubricant coats when its gap D - R - r is below contact_tolerance * r;
  // 0 = in contact (overlap). Must not exceed the largest gap tolerance of the
  // ContactResult it is computed from.
  double contact_tolerance = 0.0;
  int histogram_bins = 20;  // equal bins on [0, 1]
};

struct CoverageResult {
  std::vector<std::int32_t> particle;  // frame index of each bulk particle
  std::vector<double> coverage;        // fraction of its surface, [0, 1]
  std::vector<std::int32_t> n_caps;    // coating lubricant particles
  std::int64_t fallbacks = 0;          // particles whose union was sampled (degenerate)
  double mean = 0, std = 0;            // over bulk particles (std: population)
  double fraction_above_half = 0;      // of bulk particles with coverage > 0.5
  double fraction_above_90 = 0;        // ... > 0.9
  std::int64_t free_lubricant = 0;     // lubricant particles touching no bulk particle (bed not counted)
  std::vector<double> histogram;       // fraction of bulk particles per bin
};

// Needs the frame's contact pairs (compute_contacts). Throws
// std::invalid_argument for a contact_tolerance beyond the pair list's reach.
CoverageResult compute_coverage(const io::Frame& frame, const ContactResult& contacts,
                                const CoverageParams& params);

}  // namespace powderflow::analysis
