// The engine benchmark's three steps (driven by bench/engine_vs_liggghts.sh):
//   bench_engine_steps settle SCENE STATE [key=value ...]
//       build the chute from the seed, settle fill.settle_time inside the side
//       walls at run.time_step (all threads; the result does not depend on
//       their number), remove the walls and write the state to STATE
//   bench_engine_steps deck SCENE STATE IN_FILE STEPS DUMP_EVERY [key=value ...]
//       the LIGGGHTS deck (IN_FILE and data.scene beside it) starting from STATE
//       (or from a checkpoint's particles: LIGGGHTS starts without its contact history)
//   bench_engine_steps run SCENE STATE STEPS THREADS [key=value ...]
//       STEPS flow steps from STATE on THREADS threads; prints one line of figures.
//       STATE may also be a trajectory's checkpoint (NAME.h5): the run continues
//       it, contact history included — a flowing state, which is what a sweep's
//       steps cost (a settled state has fewer contacts and rebuilds).
// The overrides of deck and run should set the same run.time_step (the paper's 1e-5).
#include <omp.h>
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include "bench/bench_state.h"
#include "io/h5md_reader.h"
#include "io/liggghts_deck.h"
#include "io/scene.h"
#include "sim/engine.h"
#include "sim/openmp_policy.h"
#include "sim/scene_builder.h"

namespace pf = powderflow;

namespace {

int usage() {
  std::cerr << "usage: bench_engine_steps settle SCENE STATE [key=value ...]\n"
               "       bench_engine_steps deck SCENE STATE IN_FILE STEPS DUMP_EVERY [key=value ...]\n"
               "       bench_engine_steps run SCENE STATE STEPS THREADS [key=value ...]\n";
  return 2;
}

std::size_t mobile_count(const pf::io::Frame& f) {
  std::size_t mobile = 0;
  for (auto s : f.particles.species) mobile += s != pf::io::kBed;
  return mobile;
}

int report_run(pf::sim::Engine engine, std::size_t mobile, long steps, int threads) {
  const std::size_t rebuilds_before = engine.num_rebuilds();
  const auto t0 = std::chrono::steady_clock::now();
  for (long s = 0; s < steps; ++s) engine.step();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  std::printf(
      "powderflow threads=%d mobile=%zu pairs=%zu contacts=%zu steps=%ld seconds=%.4f "
      "particle_steps_per_s=%.4g "
      "peak_rss_mb=%.1f rebuilds=%zu\n",
      threads, mobile, engine.neighbors().num_pairs(), engine.num_contacts(), steps, seconds,
      static_cast<double>(mobile) * static_cast<double>(steps) / seconds, usage.ru_maxrss / 1024.0,
      engine.num_rebuilds() - rebuilds_before);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  pf::sim::choose_openmp_wait_policy(argv);
  if (argc < 4) return usage();
  const std::string mode = argv[1], scene_path = argv[2], state_path = argv[3];
  const int fixed_args = mode == "settle" ? 4 : (mode == "deck" ? 7 : (mode == "run" ? 6 : -1));
  if (fixed_args < 0 || argc < fixed_args) return usage();
  const std::vector<std::string> overrides(argv + fixed_args, argv + argc);
  try {
    const pf::io::Scene scene = pf::io::read_scene(scene_path, overrides);
    if (mode == "settle") {
      pf::sim::Engine engine(scene, pf::sim::build_chute(scene));
      engine.set_side_walls(true);
      const long steps = std::lround(scene.settle_time / scene.time_step);
      const auto t0 = std::chrono::steady_clock::now();
      for (long s = 0; s < steps; ++s) engine.step();
      engine.start_flow();
      const pf::io::Frame frame = engine.frame();
      pf::bench::write_state(state_path, frame);
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf("settled %zu mobile particles for %g tau (%ld steps of %g) in %.1f s: %s\n",
                  mobile_count(frame), scene.settle_time, steps, scene.time_step, seconds,
                  state_path.c_str());
      return 0;
    }
    const bool from_checkpoint = state_path.ends_with(".h5");
    if (mode == "deck") {
      const pf::io::Frame start = from_checkpoint ? pf::io::H5mdReader(state_path).read_checkpoint().frame
                                                  : pf::bench::read_state(state_path);
      pf::io::LiggghtsDeckOptions deck;
      deck.run_steps = std::atol(argv[5]);
      deck.dump_every = std::atol(argv[6]);
      pf::io::write_liggghts_deck(scene, start, argv[4], deck, true);
      return 0;
    }
    const long steps = std::atol(argv[4]);
    const int threads = std::atoi(argv[5]);
    omp_set_num_threads(threads);
    std::size_t mobile = 0;
    pf::sim::Engine engine = [&] {  // the start is freed before the run, as in `powderflow run`
      if (from_checkpoint) {
        const pf::io::Checkpoint checkpoint = pf::io::H5mdReader(state_path).read_checkpoint();
        mobile = mobile_count(checkpoint.frame);
        return pf::sim::Engine::from_checkpoint(scene, checkpoint);
      }
      const pf::io::Frame start = pf::bench::read_state(state_path);
      mobile = mobile_count(start);
      pf::sim::Engine settled(scene, start);
      settled.start_flow();
      return settled;
    }();
    return report_run(std::move(engine), mobile, steps, threads);
  } catch (const std::exception& e) {
    std::cerr << "bench_engine_steps: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
