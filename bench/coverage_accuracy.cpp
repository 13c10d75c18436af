// Coverage accuracy against cost: Fibonacci sampling with N points against the
// exact (Gauss-Bonnet) union, on the bulk particles of the N_r = 300 scene
// (and of N_r = 100). Prints a markdown table for docs/analysis.md.
//   OMP_NUM_THREADS=1 bench_coverage_accuracy
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "analysis/contacts/contacts.h"
#include "analysis/coverage/coverage.h"
#include "bench/synthetic_coated_scene.h"

using namespace powderflow;
using Clock = std::chrono::steady_clock;

int main() {
  std::printf("| N_r | method | N points | mean abs error | max abs error | time per particle (us) |\n");
  std::printf("| --- | --- | --- | --- | --- | --- |\n");
  for (const int per_bulk : {100, 300}) {
    const io::Frame f = bench::synthetic_coated_scene(2, 180, per_bulk);
    const auto contacts = analysis::compute_contacts(f, {});
    // Times are the best of 3 runs: the machine may be shared.
    const auto best_time = [&](const analysis::CoverageParams& params, analysis::CoverageResult& result) {
      double best = INFINITY;
      for (int r = 0; r < 3; ++r) {
        const auto t0 = Clock::now();
        result = analysis::compute_coverage(f, contacts, params);
        best = std::min(best, std::chrono::duration<double>(Clock::now() - t0).count());
      }
      return best / static_cast<double>(result.coverage.size());
    };
    analysis::CoverageResult exact;
    const double t_exact = best_time({}, exact);
    const double n = static_cast<double>(exact.coverage.size());
    std::printf("| %d | exact | - | 0 (reference; mean coverage %.4f, %lld fallbacks) | - | %.1f |\n",
                per_bulk, exact.mean, static_cast<long long>(exact.fallbacks), 1e6 * t_exact);
    for (const int points : {256, 1024, 4096, 16384, 65536, 262144}) {
      analysis::CoverageParams params;
      params.method = analysis::CoverageMethod::kSampled;
      params.samples = points;
      analysis::CoverageResult sampled;
      const double t = best_time(params, sampled);
      double mean_err = 0, max_err = 0;
      for (std::size_t k = 0; k < sampled.coverage.size(); ++k) {
        const double e = std::abs(sampled.coverage[k] - exact.coverage[k]);
        mean_err += e / n;
        max_err = std::max(max_err, e);
      }
      std::printf("| %d | sampled | %d | %.2e | %.2e | %.1f |\n", per_bulk, points, mean_err, max_err,
                  1e6 * t);
    }
  }
  return 0;
}
