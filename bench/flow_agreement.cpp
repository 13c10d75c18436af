// Physics agreement of powderflow and LIGGGHTS from the same start:
//   bench_flow_agreement SCENE STATE DUMP STEPS EVERY [key=value ...]
// runs powderflow STEPS flow steps from STATE (bench_engine_steps settle) and
// reads the LIGGGHTS dump DUMP of the deck written from the same STATE
// (bench_engine_steps deck ... STEPS EVERY). For every frame EVERY steps apart
// (step 0 excluded) both get the same analysis (analysis/): mean bulk v_x and
// phi_ref, the packing fraction of the flowing layer (docs/analysis.md,
// "Flowing layer"). Prints the block-averaged mean and standard error of each
// series and whether the two engines agree within 2 combined standard errors.
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include "analysis/averaging/block_average.h"
#include "analysis/flow/flow.h"
#include "analysis/packing/packing.h"
#include "analysis/profiles/profiles.h"
#include "bench/bench_state.h"
#include "io/liggghts_dump.h"
#include "io/scene.h"
#include "sim/engine.h"
#include "sim/openmp_policy.h"

namespace pf = powderflow;

namespace {

struct Series {
  pf::analysis::BlockAverager vx, phi;
  void add(const pf::io::Frame& f) {
    double sum = 0.0;
    std::size_t n = 0;
    double top = 0.0;
    for (std::size_t i = 0; i < f.particles.size(); ++i) {
      if (f.particles.species[i] == pf::io::kBulk) {
        sum += f.particles.vx[i];
        ++n;
      }
      top = std::max(top, f.particles.z[i] + f.particles.radius[i]);
    }
    vx.add(n ? sum / static_cast<double>(n) : 0.0);
    const auto grid = pf::analysis::make_slab_grid(0.0, top + 0.5, 0.1);
    const auto packing = pf::analysis::compute_packing(f, grid);
    const auto velocity = pf::analysis::compute_velocity_profile(f, grid);
    const auto flow =
        pf::analysis::compute_flow(packing, velocity, pf::analysis::bed_top(f), f.box.length(1), {});
    phi.add(flow.phi_reference);
  }
};

void report(const char* what, const pf::analysis::BlockEstimate& ours,
            const pf::analysis::BlockEstimate& theirs) {
  const double combined = std::hypot(ours.std_error, theirs.std_error);
  const double diff = ours.mean - theirs.mean;
  std::printf(
      "%-10s powderflow %.5f +- %.5f (n=%lld%s)  liggghts %.5f +- %.5f (n=%lld%s)  diff %.5f = %.2f sigma: "
      "%s\n",
      what, ours.mean, ours.std_error, static_cast<long long>(ours.n), ours.plateau ? "" : ", no plateau",
      theirs.mean, theirs.std_error, static_cast<long long>(theirs.n), theirs.plateau ? "" : ", no plateau",
      diff, combined > 0 ? std::abs(diff) / combined : 0.0,
      std::abs(diff) <= 2.0 * combined ? "agree" : "DISAGREE");
}

}  // namespace

int main(int argc, char** argv) {
  pf::sim::choose_openmp_wait_policy(argv);
  if (argc < 6) {
    std::cerr << "usage: bench_flow_agreement SCENE STATE DUMP STEPS EVERY [key=value ...]\n";
    return 2;
  }
  const long steps = std::atol(argv[4]), every = std::atol(argv[5]);
  const std::vector<std::string> overrides(argv + 6, argv + argc);
  try {
    const pf::io::Scene scene = pf::io::read_scene(argv[1], overrides);
    Series ours, theirs;
    pf::sim::Engine engine(scene, pf::bench::read_state(argv[2]));
    engine.start_flow();
    for (long s = 1; s <= steps; ++s) {
      engine.step();
      if (s % every == 0) ours.add(engine.frame());
    }
    pf::io::LiggghtsDumpOptions options;
    options.species_of_type = {{1, pf::io::kBulk}, {2, pf::io::kLubricant}, {3, pf::io::kBed}};
    options.time_step = scene.time_step;
    pf::io::LiggghtsDumpReader reader(argv[3], options);
    pf::io::Frame f;
    while (reader.next(f)) {
      if (f.step > 0) theirs.add(f);
    }
    std::printf("flow window %ld steps of %g tau, a sample every %ld steps\n", steps, scene.time_step, every);
    report("bulk_vx", ours.vx.estimate(), theirs.vx.estimate());
    report("phi_layer", ours.phi.estimate(), theirs.phi.estimate());
  } catch (const std::exception& e) {
    std::cerr << "bench_flow_agreement: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
