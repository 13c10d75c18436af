// The chute protocol of the paper (sec. 2) as one call: fill, settle inside
// the side walls, remove them, flow for scene.duration while writing the H5MD
// trajectory (frames, kinetic energy, checkpoints at every flush, the
// steady-state time). The caller (apps/cmd_run.cpp) only formats progress.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "io/frame.h"
#include "io/scene.h"

namespace powderflow::sim {

struct RunProgress {
  bool settling = false;  // filling phase (before t = 0)
  std::int64_t step = 0;  // of the current phase
  std::int64_t total_steps = 0;
  double time = 0.0;  // tau, of the current phase
  double kinetic_energy = 0.0;
  std::size_t particles = 0;  // mobile at the start of the phase
  std::size_t drained = 0;    // fallen out of the chute so far (Engine::num_drained)
  std::size_t recycled = 0;   // re-entered above the flow so far (Engine::num_recycled)
};

// "  drained N" and/or "  recycled N" for a progress line; empty while nothing
// has crossed the drain plane.
std::string drain_counts_text(const RunProgress& p);

struct RunOptions {
  std::string output;
  bool overwrite = false;
  std::vector<std::string> restart_overrides;  // only with continue_chute / continue_chute_into
  // continue_chute_into: write the starting state and its checkpoint, no step.
  bool checkpoint_only = false;
  // Called every few hundred steps; must be cheap.
  std::function<void(const RunProgress&)> progress;
  // Start-up report lines (time steps, equilibrium overlaps, filling).
  std::function<void(const std::string&)> info;
  // Set asynchronously (a signal handler) to stop early: the flow runs on to
  // its next output frame, writes it with a checkpoint and returns
  // (RunSummary::stopped); while filling, the run returns at once.
  const std::atomic<bool>* stop = nullptr;
};

struct RunSummary {
  std::array<std::size_t, io::kNumSpecies> count{};  // per species code
  std::int64_t settle_steps = 0, flow_steps = 0;     // performed by this call
  double wall_seconds = 0.0;
  double stepping_seconds = 0.0;           // of wall_seconds, in the step loops (not writing frames)
  double particle_steps_per_second = 0.0;  // mobile particle-steps / stepping_seconds
  std::size_t frames_written = 0;          // by this call
  std::size_t neighbor_rebuilds = 0;       // by this call
  std::size_t frames_in_file = 0;
  std::size_t drained = 0;  // particles fallen out of the chute by the end (Engine::num_drained)
  std::size_t recycled = 0;                 // re-entries above the flow by the end (Engine::num_recycled)
  std::optional<double> steady_state_time;  // tau of flow
  double final_time = 0.0;
  bool stopped = false;  // by RunOptions::stop, before the run's end
};

// A new run from a scene. Throws sim::StabilityError (the trajectory written
// so far is flushed, closed and valid) or std::runtime_error.
RunSummary run_chute(const io::Scene& scene, const RunOptions& options);

// Continues the run in `path` from its last checkpoint, in the same file, up
// to the stored scene's duration (options.restart_overrides may change it).
RunSummary continue_chute(const std::string& path, const RunOptions& options);

// Continues the run in `source` from its last checkpoint into a new file,
// options.output (a segment; `source` is only read). The segment holds the
// frames after the checkpoint (none repeated, so segments analyse and merge
// without overlap) and a checkpoint at its start, so it is a restart point
// from the first moment. With options.checkpoint_only it holds just the
// checkpoint and its state as one frame (a few MB to carry a run to another
// machine). The recorded steady-state time carries over.
RunSummary continue_chute_into(const std::string& source, const RunOptions& options);

}  // namespace powderflow::sim
