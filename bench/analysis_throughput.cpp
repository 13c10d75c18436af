// Analysis throughput at the N_r = 300 scene size (~55,000 particles):
// contacts + exact coverage + packing and velocity profiles + flow per frame,
// over frames generated one at a time (memory must not grow with frames).
//   bench_analysis_throughput [FRAMES=100]   (threads: OMP_NUM_THREADS)
#include <omp.h>
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>

#include "analysis/contacts/contacts.h"
#include "analysis/coverage/coverage.h"
#include "analysis/flow/flow.h"
#include "analysis/packing/packing.h"
#include "analysis/profiles/profiles.h"
#include "bench/synthetic_coated_scene.h"

using namespace powderflow;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 100;
  if (frames < 1) {
    std::fprintf(stderr, "usage: bench_analysis_throughput [FRAMES >= 1]\n");
    return 2;
  }
  const io::Frame base = bench::synthetic_coated_scene(1);
  std::size_t counts[io::kNumSpecies] = {};
  for (const auto s : base.particles.species) ++counts[s];
  std::printf("scene: %zu particles (bulk %zu, lubricant %zu, bed %zu), %d threads\n", base.particles.size(),
              counts[io::kBulk], counts[io::kLubricant], counts[io::kBed], omp_get_max_threads());
  const auto grid = analysis::make_slab_grid(0, 13, 0.1);
  double t_contacts = 0, t_coverage = 0, t_profiles = 0;
  double n_pl = 0, coverage = 0, q = 0;
  std::int64_t fallbacks = 0;
  const auto seconds = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
  };
  // CPU time of all threads: on a shared machine wall time also counts waiting.
  const auto cpu_now = [] {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
  };
  double cpu = 0, cpu_contacts = 0, cpu_coverage = 0;
  for (int k = 0; k < frames; ++k) {
    io::Frame f = base;
    bench::jitter(f, static_cast<std::uint64_t>(k) + 10, 1e-4);
    const double c0 = cpu_now();
    const auto t0 = Clock::now();
    const auto contacts = analysis::compute_contacts(f, {});
    const auto t1 = Clock::now();
    const double c1 = cpu_now();
    const auto cov = analysis::compute_coverage(f, contacts, {});
    const auto t2 = Clock::now();
    const double c2 = cpu_now();
    const auto packing = analysis::compute_packing(f, grid);
    const auto velocity = analysis::compute_velocity_profile(f, grid);
    const auto flow = analysis::compute_flow(packing, velocity, analysis::bed_top(f), f.box.length(1), {});
    const auto t3 = Clock::now();
    cpu += cpu_now() - c0;
    cpu_contacts += c1 - c0;
    cpu_coverage += c2 - c1;
    t_contacts += seconds(t0, t1);
    t_coverage += seconds(t1, t2);
    t_profiles += seconds(t2, t3);
    n_pl += static_cast<double>(contacts.n(io::kBulk, io::kLubricant));
    coverage += cov.mean;
    fallbacks += cov.fallbacks;
    q += flow.flow_rate;
  }
  const double total = t_contacts + t_coverage + t_profiles;
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  std::printf("frames: %d\n", frames);
  std::printf("per frame: contacts %.1f ms, coverage %.1f ms, profiles+flow %.1f ms, total %.1f ms\n",
              1e3 * t_contacts / frames, 1e3 * t_coverage / frames, 1e3 * t_profiles / frames,
              1e3 * total / frames);
  std::printf(
      "throughput: %.1f frames/s (wall); CPU time %.1f ms per frame (all threads: contacts %.1f, coverage "
      "%.1f)\n",
      frames / total, 1e3 * cpu / frames, 1e3 * cpu_contacts / frames, 1e3 * cpu_coverage / frames);
  std::printf("mean n_pl %.0f, mean coverage %.4f, coverage fallbacks %lld, mean Q_p %.3f\n", n_pl / frames,
              coverage / frames, static_cast<long long>(fallbacks), q / frames);
  std::printf("peak RSS: %.1f MB\n", usage.ru_maxrss / 1024.0);
  return 0;
}
