#include "sim/chute_run.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <sstream>

#include "io/h5md_reader.h"
#include "io/h5md_writer.h"
#include "io/shell_word.h"
#include "sim/engine.h"
#include "sim/scene_builder.h"

namespace powderflow::sim {

namespace fs = std::filesystem;

std::string drain_counts_text(const RunProgress& p) {
  std::string text;
  if (p.drained > 0) text += "  drained " + std::to_string(p.drained);
  if (p.recycled > 0) text += "  recycled " + std::to_string(p.recycled);
  return text;
}

namespace {

using Clock = std::chrono::steady_clock;
constexpr std::int64_t kProgressEvery = 100;  // steps between progress callbacks

std::int64_t steps_for(double duration, double dt) {
  return std::max<std::int64_t>(0, std::llround(duration / dt));
}

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::size_t mobile_count(const Engine& e) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < e.particles().size(); ++i) n += e.particles().fixed(i) ? 0 : 1;
  return n;
}

void report_startup(const Engine& e, const io::Scene& scene, const RunOptions& options) {
  if (!options.info) return;
  const TimestepReport& r = e.timestep_report();
  options.info(format_timestep_report(r));
  std::ostringstream line;
  line << "time step " << scene.time_step << " tau; stable <= " << r.stable_dt
       << " tau (shortest Hertz contact / " << kStepsPerContact
       << "), restitution within 1 % <= " << r.restitution_dt << " tau";
  if (scene.time_step > r.stable_dt) line << " -- WARNING: the time step is above the stable one";
  options.info(line.str());
  // The square hole of a simple cubic bed has radius sqrt(2)/2 pitch - r_bed.
  const double hole = std::sqrt(0.5) * scene.bed_spacing - 0.5 * scene.bed_diameter;
  if (!scene.bed_backing_wall && scene.lubricant.count > 0 &&
      0.5 * scene.lubricant.smallest_diameter() < hole) {
    const std::string fits =
        "bed.backing_wall is off and lubricant (r = " + std::to_string(0.5 * scene.lubricant.diameter) +
        ") fits through the bed's holes (radius " + std::to_string(hole) +
        "): it will fall out of the chute at z < " + std::to_string(e.drain_height()) +
        " (bed.drain_depth) and ";
    options.info(scene.bed_drain == io::DrainFate::kLeave
                     ? "WARNING: " + fits + "leave the run (bed.drain = leave)"
                     : fits + "re-enter at rest above the flow (bed.drain = recycle)");
  }
  std::ostringstream lists;
  lists << "neighbour list: Verlet skin " << e.skin() << " d_p (" << kSkinFraction
        << " x the smallest mobile diameter, less if the box is small), " << e.neighbors().num_pairs()
        << " candidate pairs";
  options.info(lists.str());
}

void fill_summary_counts(const Engine& e, RunSummary& s) {
  s.count = {};
  for (auto sp : e.particles().species) ++s.count[static_cast<std::size_t>(sp)];
}

RunProgress progress_of(const Engine& e, bool settling, std::int64_t total, std::size_t mobile) {
  RunProgress p;
  p.settling = settling;
  p.step = e.step_count();
  p.total_steps = total;
  p.time = e.time();
  p.kinetic_energy = e.kinetic_energy();
  p.particles = mobile;
  p.drained = e.num_drained();
  p.recycled = e.num_recycled();
  return p;
}

void maybe_checkpoint(const Engine& engine, io::H5mdWriter& writer, const io::Scene& scene, bool last) {
  const auto frames = static_cast<std::int64_t>(writer.num_frames());
  if (last || (scene.flush_every > 0 && frames % scene.flush_every == 0)) {
    writer.write_checkpoint(engine.checkpoint());
  }
}

void append_observables(const Engine& engine, io::H5mdWriter& writer) {
  writer.append_observables(engine.step_count(), engine.time(), engine.kinetic_energy(),
                            static_cast<std::int64_t>(engine.num_drained() + engine.num_recycled()));
}

// Output at every output_interval; frames already in the file (a restart
// after a crash between a flush and its checkpoint) are not written again.
void write_output(Engine& engine, io::H5mdWriter& writer, const io::Scene& scene, bool last,
                  RunSummary& summary) {
  if (engine.step_count() <= writer.last_step()) return;
  writer.append(engine.frame());
  append_observables(engine, writer);
  ++summary.frames_written;
  maybe_checkpoint(engine, writer, scene, last);
}

// run.after_steady > 0: the flow ends that long after the steady state began
// (the paper's protocol: run to steady state, then average over a window).
bool window_complete(const Engine& engine, const io::Scene& scene) {
  const auto t_s = engine.steady_state_time();
  return scene.after_steady > 0.0 && t_s &&
         engine.time() >= *t_s + scene.after_steady - 0.5 * scene.time_step;
}

// A restart whose checkpoint is already at the run's end has nothing to run:
// the message saying so and which key to raise, or nullopt.
std::optional<std::string> nothing_to_run(const std::string& path, const Engine& engine,
                                          const io::Scene& scene) {
  std::ostringstream why;
  if (engine.step_count() >= engine.step_at(scene.duration)) {
    why << "run.duration = " << scene.duration << " tau";
  } else if (window_complete(engine, scene)) {
    why << "steady since t = " << *engine.steady_state_time()
        << " tau, + run.after_steady = " << scene.after_steady << " tau";
  } else {
    return std::nullopt;
  }
  std::ostringstream msg;
  msg << path << ": nothing to run: its checkpoint (t = " << engine.time()
      << " tau) is already at the run's end (" << why.str()
      << "); raise run.duration or run.after_steady with --set";
  return msg.str();
}

void flow(Engine& engine, io::H5mdWriter& writer, const io::Scene& scene, const RunOptions& options,
          RunSummary& summary, double& stepping_seconds) {
  const std::int64_t total = engine.step_at(scene.duration);
  const std::int64_t out_every =
      std::max<std::int64_t>(1, std::llround(scene.output_interval / scene.time_step));
  const std::size_t mobile = mobile_count(engine);
  const auto t0 = Clock::now();
  bool done = engine.step_count() >= total || window_complete(engine, scene);
  while (!done) {
    engine.step();
    ++summary.flow_steps;
    if (engine.steady_state_just_detected()) writer.set_steady_state_time(*engine.steady_state_time());
    const std::int64_t s = engine.step_count();
    done = s >= total || window_complete(engine, scene);
    const bool on_grid = (s - engine.clock_origin_step()) % out_every == 0;
    // A stop waits for the next frame: frames stay on the output grid.
    if (on_grid && !done && options.stop && options.stop->load()) done = summary.stopped = true;
    if (on_grid || done) write_output(engine, writer, scene, done, summary);
    if (options.progress && s % kProgressEvery == 0) {
      options.progress(progress_of(engine, false, total, mobile));
    }
  }
  stepping_seconds += seconds_since(t0);
}

template <class Body>
void closing_on_error(io::H5mdWriter& writer, Body&& body) {
  try {
    body();
  } catch (...) {
    // Leave a valid file behind: everything appended so far is flushed.
    try {
      writer.close();
    } catch (...) {
    }
    throw;
  }
}

void finish(const Engine& engine, io::H5mdWriter& writer, RunSummary& summary, Clock::time_point t_start,
            double stepping_seconds) {
  summary.frames_in_file = writer.num_frames();
  writer.close();
  fill_summary_counts(engine, summary);
  summary.wall_seconds = seconds_since(t_start);
  summary.stepping_seconds = stepping_seconds;
  const double steps = static_cast<double>(summary.settle_steps + summary.flow_steps);
  summary.particle_steps_per_second =
      stepping_seconds > 0.0 ? steps * static_cast<double>(mobile_count(engine)) / stepping_seconds : 0.0;
  summary.steady_state_time = engine.steady_state_time();
  summary.final_time = engine.time();
  summary.neighbor_rebuilds = engine.num_rebuilds();
  summary.drained = engine.num_drained();
  summary.recycled = engine.num_recycled();
}

}  // namespace

RunSummary run_chute(const io::Scene& scene, const RunOptions& options) {
  const auto t_start = Clock::now();
  RunSummary summary;
  FillReport fill;
  const io::Frame initial = build_chute(scene, &fill);
  if (options.info) {
    // Settled height if the mobile volume packs at phi = 0.58 above the bed centres.
    double volume = 0.0;
    for (std::size_t i = 0; i < initial.particles.size(); ++i) {
      if (initial.particles.species[i] == io::kBed) continue;
      volume += 4.0 / 3.0 * std::numbers::pi * std::pow(initial.particles.radius[i], 3);
    }
    std::ostringstream line;
    line << "filling: " << fill.bed << " bed, " << fill.bulk << " bulk, " << fill.lubricant << " lubricant ("
         << fill.lubricant_attached << " attached to bulk) particles up to z = " << fill.top
         << " d_p; at packing fraction 0.58 they fill to ~"
         << volume / (0.58 * scene.length_x * scene.length_y) << " d_p (fill.height = " << scene.fill_height
         << "); settling " << scene.settle_time << " tau inside side walls";
    options.info(line.str());
  }
  Engine engine(scene, initial);
  report_startup(engine, scene, options);

  io::H5mdWriterOptions wopt = io::H5mdWriterOptions::from_scene(scene);
  wopt.overwrite = options.overwrite;
  io::H5mdWriter writer(options.output, scene, initial, wopt);
  double stepping_seconds = 0.0;
  closing_on_error(writer, [&] {
    const std::int64_t settle = steps_for(scene.settle_time, scene.time_step);
    const std::size_t mobile = mobile_count(engine);
    const auto t0 = Clock::now();
    engine.set_side_walls(true);
    for (std::int64_t k = 0; k < settle; ++k) {
      if (options.stop && options.stop->load()) {
        summary.stopped = true;  // nothing to keep before the flow starts
        return;
      }
      engine.step();
      ++summary.settle_steps;
      if (options.progress && engine.step_count() % kProgressEvery == 0) {
        options.progress(progress_of(engine, true, settle, mobile));
      }
    }
    stepping_seconds += seconds_since(t0);
    engine.start_flow();
    write_output(engine, writer, scene, steps_for(scene.duration, scene.time_step) == 0, summary);
    flow(engine, writer, scene, options, summary, stepping_seconds);
  });
  finish(engine, writer, summary, t_start, stepping_seconds);
  return summary;
}

namespace {

// The scene stored in `path` (with the restart's overrides) and the engine
// rebuilt from its last checkpoint, reported.
struct Restart {
  io::Scene scene;
  Engine engine;
  double stored_time_step;  // the continued run's, before the overrides
};

Restart restart_from(const std::string& path, const RunOptions& options) {
  const io::H5mdReader reader(path);
  // The resolved text holds every key, overrides of the original run included.
  const io::SceneRecord& record = reader.scene();
  io::Scene scene = io::parse_scene(record.resolved, record.source, options.restart_overrides);
  Engine engine = Engine::from_checkpoint(scene, reader.read_checkpoint());
  if (options.info) {
    std::ostringstream line;
    line << "restart from the checkpoint at step " << engine.step_count() << " (t = " << engine.time()
         << " tau) of " << path;
    options.info(line.str());
  }
  report_startup(engine, scene, options);
  const double stored_dt = io::parse_scene(record.resolved, record.source).time_step;
  return {std::move(scene), std::move(engine), stored_dt};
}

}  // namespace

RunSummary continue_chute(const std::string& path, const RunOptions& options) {
  const auto t_start = Clock::now();
  RunSummary summary;
  Restart restart = restart_from(path, options);
  const io::Scene& scene = restart.scene;
  Engine& engine = restart.engine;
  if (scene.time_step != restart.stored_time_step) {
    // Frames written past the checkpoint (a stability stop, a kill) sit on
    // the old step's grid: appending the new one would repeat their times.
    std::ostringstream msg;
    msg << path << ": run.time_step " << scene.time_step << " differs from the run's "
        << restart.stored_time_step << ": continue it into a new file (powderflow run --restart "
        << io::shell_word(path) << " -o NEXT.h5 --set run.time_step=...)";
    throw std::runtime_error(msg.str());
  }
  // In place a finished run stays as it is (a run killed after its last
  // checkpoint is complete): say so, write nothing.
  if (const auto nothing = nothing_to_run(path, engine, scene); nothing && options.info)
    options.info(*nothing);
  io::H5mdWriterOptions wopt = io::H5mdWriterOptions::from_scene(scene);
  io::H5mdWriter writer = io::H5mdWriter::open_append(path, wopt);
  double stepping_seconds = 0.0;
  closing_on_error(writer, [&] { flow(engine, writer, scene, options, summary, stepping_seconds); });
  finish(engine, writer, summary, t_start, stepping_seconds);
  return summary;
}

RunSummary continue_chute_into(const std::string& source, const RunOptions& options) {
  const auto t_start = Clock::now();
  if (fs::exists(options.output) && fs::exists(source) && fs::equivalent(options.output, source)) {
    throw std::runtime_error(options.output +
                             ": is the trajectory being continued; give another file, or "
                             "continue it in place");
  }
  RunSummary summary;
  Restart restart = restart_from(source, options);
  const io::Scene& scene = restart.scene;
  Engine& engine = restart.engine;
  // Into a new file it would be an empty segment: refused.
  if (const auto nothing = nothing_to_run(source, engine, scene); nothing && !options.checkpoint_only) {
    throw std::runtime_error(*nothing);
  }
  io::H5mdWriterOptions wopt = io::H5mdWriterOptions::from_scene(scene);
  wopt.overwrite = options.overwrite;
  const io::Frame start = engine.frame();
  io::H5mdWriter writer(options.output, scene, start, wopt);
  double stepping_seconds = 0.0;
  closing_on_error(writer, [&] {
    if (const auto t_s = engine.steady_state_time()) writer.set_steady_state_time(*t_s);
    if (options.checkpoint_only) {
      // The state as a frame too: the file renders and exports like a trajectory.
      writer.append(start);
      append_observables(engine, writer);
      ++summary.frames_written;
    }
    writer.write_checkpoint(engine.checkpoint());
    if (!options.checkpoint_only) flow(engine, writer, scene, options, summary, stepping_seconds);
  });
  finish(engine, writer, summary, t_start, stepping_seconds);
  return summary;
}

}  // namespace powderflow::sim
