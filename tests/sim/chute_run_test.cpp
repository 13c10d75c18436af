// The run protocol with its trajectory file (sim/chute_run.h): restart
// equivalence through the file and the CLI, and a stability error that
// leaves a valid trajectory behind.
#include "sim/chute_run.h"

#include <gtest/gtest.h>
#include <omp.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "io/h5md_reader.h"
#include "io/h5md_writer.h"
#include "io/shell_word.h"
#include "sim/engine.h"
#include "sim/scene_builder.h"
#include "tests/sim/seed_scene.h"
#include "tests/sim/shots.h"

namespace powderflow::sim {
namespace {

namespace fs = std::filesystem;
using io::shell_word;

fs::path temp_dir() {
  // A space in the name: the command-line tests must quote their paths.
  const fs::path dir = fs::temp_directory_path() / ("powderflow chute-run-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir;
}

io::Scene tiny_run_scene() {
  io::Scene s = test::seed_scene();
  s.length_x = 3.0;
  s.length_y = 3.0;
  s.bulk.count = 12;
  s.number_ratio = 10;
  s.lubricant.count = 120;
  s.time_step = 1e-5;
  s.settle_time = 0.002;
  s.duration = 0.004;
  s.output_interval = 0.001;
  s.flush_every = 1;
  s.check_every = 50;
  s.steady_window = 0.001;
  return s;
}

// A new run of `scene` for `duration` tau of flow into `path` (replaced).
RunSummary run_for(io::Scene scene, double duration, const std::string& path) {
  scene.duration = duration;
  RunOptions options;
  options.output = path;
  options.overwrite = true;
  return run_chute(scene, options);
}

// Frames of `segment` equal the frames of `whole` from frame `offset` on, bit for bit.
void expect_segment_of(const std::string& whole_path, std::size_t offset, const std::string& segment_path) {
  const io::H5mdReader whole(whole_path), segment(segment_path);
  ASSERT_EQ(whole.num_frames(), offset + segment.num_frames());
  for (std::size_t k = 0; k < segment.num_frames(); ++k) {
    const io::Frame fw = whole.read_frame(offset + k), fs = segment.read_frame(k);
    EXPECT_EQ(fw.step, fs.step);
    EXPECT_EQ(fw.time, fs.time);
    EXPECT_TRUE(fw.particles.x == fs.particles.x) << "frame " << k;
    EXPECT_TRUE(fw.particles.z == fs.particles.z) << "frame " << k;
    EXPECT_TRUE(fw.particles.vx == fs.particles.vx) << "frame " << k;
    EXPECT_TRUE(fw.particles.wy == fs.particles.wy) << "frame " << k;
  }
}

void expect_same_frames(const std::string& a_path, const std::string& b_path) {
  expect_segment_of(a_path, 0, b_path);
}

// Continuing `source` into `output` is refused as having nothing to run, the
// message naming `key` (the key to raise), and `output` is not created.
void expect_nothing_to_run(const std::string& source, const fs::path& output, const std::string& key) {
  RunOptions options;
  options.output = output.string();
  try {
    continue_chute_into(source, options);
    ADD_FAILURE() << "a restart at the run's end must be refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("nothing to run"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(output));
}

TEST(ChuteRun, RestartInTheSameFileGivesTheUninterruptedTrajectory) {
  omp_set_num_threads(1);
  const fs::path dir = temp_dir();
  const io::Scene scene = tiny_run_scene();
  const std::string whole = (dir / "whole.h5").string(), half = (dir / "half.h5").string();
  EXPECT_EQ(run_for(scene, scene.duration, whole).frames_in_file, 5u);  // t = 0, 0.001, ..., 0.004
  run_for(scene, 0.002, half);
  RunOptions more;
  more.restart_overrides = {"run.duration=0.004"};
  const RunSummary rest = continue_chute(half, more);
  EXPECT_EQ(rest.flow_steps, 200);
  EXPECT_EQ(rest.frames_in_file, 5u);
  expect_same_frames(whole, half);
  fs::remove_all(dir);
}

// A run carried in pieces (segment files, or a checkpoint-only file taken to
// another machine) is the uninterrupted run, and the source file is not touched.
TEST(ChuteRun, SegmentsAndCheckpointFilesContinueTheUninterruptedTrajectory) {
  omp_set_num_threads(1);
  const fs::path dir = temp_dir();
  io::Scene scene = tiny_run_scene();
  scene.steady_tolerance = 0.9;  // steady after one window: the recorded time must carry over
  scene.steady_blocks = 1;
  RunOptions whole, half;
  whole.output = (dir / "whole.h5").string();
  half.output = (dir / "half.h5").string();
  const RunSummary full = run_for(scene, scene.duration, whole.output);
  ASSERT_EQ(full.frames_in_file, 5u);
  ASSERT_TRUE(full.steady_state_time);
  run_for(scene, 0.002, half.output);
  const auto half_size = fs::file_size(half.output);

  RunOptions segment;
  segment.output = (dir / "segment.h5").string();
  segment.restart_overrides = {"run.duration=0.004"};
  const RunSummary rest = continue_chute_into(half.output, segment);
  EXPECT_EQ(rest.flow_steps, 200);
  EXPECT_EQ(rest.frames_in_file, 2u) << "t = 0.003, 0.004: the checkpoint's frame is in the source";
  expect_segment_of(whole.output, 3, segment.output);
  EXPECT_EQ(io::H5mdReader(segment.output).steady_state_time(), full.steady_state_time);
  EXPECT_EQ(io::H5mdReader(half.output).num_frames(), 3u);
  EXPECT_EQ(fs::file_size(half.output), half_size) << "the source is only read";

  RunOptions carry;
  carry.output = (dir / "checkpoint.h5").string();
  carry.checkpoint_only = true;
  const RunSummary carried = continue_chute_into(half.output, carry);
  EXPECT_EQ(carried.flow_steps, 0);
  EXPECT_EQ(carried.frames_in_file, 1u);
  expect_segment_of(half.output, 2, carry.output);
  RunOptions from_carry;
  from_carry.output = (dir / "from_checkpoint.h5").string();
  from_carry.restart_overrides = {"run.duration=0.004"};
  continue_chute_into(carry.output, from_carry);
  expect_segment_of(whole.output, 3, from_carry.output);

  // Restarted without a longer run.duration there is nothing to run: refused
  // with the key to raise, and no empty file is left behind.
  expect_nothing_to_run(half.output, dir / "nothing.h5", "run.duration = 0.002 tau");
  // In place it is a no-op that says so (a run killed after its last checkpoint is complete).
  RunOptions in_place;
  in_place.output = half.output;
  std::string said;
  in_place.info = [&](const std::string& line) { said += line + "\n"; };
  EXPECT_EQ(continue_chute(half.output, in_place).flow_steps, 0);
  EXPECT_NE(said.find("nothing to run"), std::string::npos) << said;
  EXPECT_EQ(io::H5mdReader(half.output).num_frames(), 3u);

  RunOptions onto_itself;
  onto_itself.output = half.output;
  onto_itself.overwrite = true;
  EXPECT_THROW(continue_chute_into(half.output, onto_itself), std::runtime_error);
  EXPECT_THROW(continue_chute_into(half.output, segment), std::runtime_error) << "exists, no overwrite";
  expect_segment_of(whole.output, 3, segment.output);
  EXPECT_EQ(fs::file_size(half.output), half_size);
  fs::remove_all(dir);
}

// A run stopped by the stability error is continued from its checkpoint at a
// smaller step: the clock goes on from the checkpoint's time (frames at the
// output interval after it), steps keep counting up, the state carries over,
// and the new clock survives a further restart.
TEST(ChuteRun, ASmallerTimeStepAtARestartKeepsTheClock) {
  omp_set_num_threads(1);
  const fs::path dir = temp_dir();
  io::Scene fine = tiny_run_scene();  // dt 1e-5
  io::Scene coarse = fine;
  coarse.time_step = 2e-5;
  const std::string whole = (dir / "fine.h5").string(), half = (dir / "coarse.h5").string();
  run_for(fine, 0.004, whole);
  run_for(coarse, 0.002, half);  // checkpoint at step 100, t = 0.002

  RunOptions finer;
  finer.output = (dir / "finer.h5").string();
  finer.restart_overrides = {"run.duration=0.004", "run.time_step=1e-5"};
  const RunSummary rest = continue_chute_into(half, finer);
  EXPECT_EQ(rest.flow_steps, 200) << "0.002 tau at 1e-5";
  {
    const io::H5mdReader seg(finer.output), ref(whole);
    ASSERT_EQ(seg.num_frames(), 2u);
    for (std::size_t k = 0; k < 2; ++k) {
      const io::Frame f = seg.read_frame(k), g = ref.read_frame(3 + k);
      EXPECT_NEAR(f.time, 0.003 + 0.001 * static_cast<double>(k), 1e-15);
      EXPECT_EQ(f.step, 200 + 100 * static_cast<std::int64_t>(k));
      // The mixture is still falling freely (settled 0.002 tau from its fill
      // lattice): velocity Verlet is exact under constant gravity at any step,
      // so the state carried across the change of step must agree to rounding
      // (a mis-scaled velocity or a stale half kick would show by far more).
      double worst = 0;
      for (std::size_t i = 0; i < f.particles.size(); ++i) {
        worst = std::max(worst, std::abs(f.particles.z[i] - g.particles.z[i]));
      }
      EXPECT_LT(worst, 1e-12) << "frame " << k;
    }
  }

  // The checkpoint at 0.004 carries the new clock: continuing it in place at
  // 1e-5 is the run continued at 1e-5 in one go, bit for bit.
  RunOptions longer;
  longer.output = (dir / "longer.h5").string();
  longer.restart_overrides = {"run.duration=0.006", "run.time_step=1e-5"};
  continue_chute_into(half, longer);
  RunOptions on;
  on.restart_overrides = {"run.duration=0.006"};
  continue_chute(finer.output, on);
  expect_same_frames(longer.output, finer.output);
  // In place, another step is refused (frames past the checkpoint would
  // repeat times), naming the file and the way out; the file is untouched.
  const auto size = fs::file_size(half);
  RunOptions in_place;
  in_place.restart_overrides = {"run.duration=0.004", "run.time_step=1e-5"};
  try {
    continue_chute(half, in_place);
    ADD_FAILURE() << "a changed step continued in place";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(half + ": run.time_step 1e-05 differs from the run's 2e-05"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("-o NEXT.h5"), std::string::npos) << e.what();
  }
  EXPECT_EQ(fs::file_size(half), size);
  fs::remove_all(dir);
}

TEST(ChuteRun, CommandLineRunAndRestart) {
  const fs::path dir = temp_dir();
  const std::string demo = shell_word(std::string(POWDERFLOW_SOURCE_DIR) + "/examples/demo.ini");
  const std::string common = " --quiet --set fill.settle_time=0.001 --set run.output_interval=0.001";
  const fs::path whole = dir / "cli_whole.h5", part = dir / "cli_part.h5";
  const std::string bin = shell_word(POWDERFLOW_BINARY);
  ASSERT_EQ(std::system((bin + " run " + demo + " -o " + shell_word(whole) + common +
                         " --set run.duration=0.003 > /dev/null")
                            .c_str()),
            0);
  ASSERT_EQ(std::system((bin + " run " + demo + " -o " + shell_word(part) + common +
                         " --set run.duration=0.001 > /dev/null")
                            .c_str()),
            0);
  EXPECT_NE(
      std::system((bin + " run " + demo + " -o " + shell_word(part) + common + " 2> /dev/null").c_str()), 0)
      << "an existing file needs --force";
  ASSERT_EQ(std::system((bin + " run --restart " + shell_word(part) +
                         " --quiet --threads 2 --set run.duration=0.003 > /dev/null")
                            .c_str()),
            0);
  expect_same_frames(whole.string(), part.string());
  fs::remove_all(dir);
}

// A stop request (RunOptions::stop, set by the signal handler of `powderflow
// run`) ends the flow at the next output frame with a checkpoint there, so
// the run continues from it to the uninterrupted trajectory. flush_every = 10:
// only the stop's own checkpoint lies within these three frames.
TEST(ChuteRun, AStopRequestEndsAtTheNextFrameWithACheckpoint) {
  omp_set_num_threads(1);
  const fs::path dir = temp_dir();
  io::Scene scene = tiny_run_scene();
  scene.flush_every = 10;
  const std::string whole = (dir / "whole.h5").string(), stopped = (dir / "stopped.h5").string();
  run_for(scene, scene.duration, whole);
  std::atomic<bool> stop{false};
  RunOptions options;
  options.output = stopped;
  options.overwrite = true;
  options.stop = &stop;
  options.progress = [&stop](const RunProgress& p) {
    if (!p.settling && p.step == 100) stop = true;  // just after the frame at t = 0.001
  };
  const RunSummary first = run_chute(scene, options);
  EXPECT_TRUE(first.stopped);
  EXPECT_NEAR(first.final_time, 0.002, 1e-12) << "on to the next frame, no further";
  EXPECT_EQ(first.frames_in_file, 3u);
  const RunSummary rest = continue_chute(stopped, {});
  EXPECT_FALSE(rest.stopped);
  EXPECT_EQ(rest.flow_steps, 200) << "from the stop's checkpoint";
  expect_same_frames(whole, stopped);

  // Asked before the flow starts, the run returns at once without a frame.
  RunOptions early = options;
  early.progress = nullptr;
  const RunSummary none = run_chute(scene, early);
  EXPECT_TRUE(none.stopped);
  EXPECT_EQ(none.frames_in_file, 0u);
  EXPECT_EQ(none.settle_steps, 0);
  fs::remove_all(dir);
}

// SIGTERM to `powderflow run`: it stops at its next frame, exits 128 + 15,
// and the file continues with --restart (its last frame is its checkpoint).
// A SIGSTOP pause before it is reported apart from the wall time.
TEST(ChuteRun, SigtermStopsTheCommandAtAFrameItCanContinueFrom) {
  const fs::path dir = temp_dir();
  const std::string demo = shell_word(std::string(POWDERFLOW_SOURCE_DIR) + "/examples/demo.ini");
  const fs::path out = dir / "term.h5", log = dir / "term.log", status = dir / "term.status",
                 report = dir / "term.stdout";
  const std::string run = shell_word(POWDERFLOW_BINARY) + " run " + demo + " -o " + shell_word(out) +
                          " --force --set fill.settle_time=0 --set run.output_interval=0.001"
                          " --set run.flush_every=1000 --set run.duration=100";
  // A background shell starts the run, records its pid, and its exit status once it ends.
  const fs::path pid = dir / "pid";
  ASSERT_EQ(std::system(("(" + run + " > " + shell_word(report) + " 2> " + shell_word(log) + " & echo $! > " +
                         shell_word(pid) + "; wait $!; echo $? > " + shell_word(status) + ") &")
                            .c_str()),
            0);
  const auto read = [](const fs::path& p) {
    std::ifstream in(p);
    return std::string((std::istreambuf_iterator<char>(in)), {});
  };
  // Signal once the start-up report ends (the handler stands by then; with no
  // settling the flow starts at once, and its first frame is written).
  for (int k = 0; k < 1200 && read(log).find("neighbour list") == std::string::npos; ++k) ::usleep(50000);
  ASSERT_NE(read(log).find("neighbour list"), std::string::npos) << read(log);
  // Stopped for 3 s first (as a session frees the cores): the summary says so.
  ASSERT_EQ(std::system(("kill -STOP $(cat " + shell_word(pid) + ") && sleep 3 && kill -CONT $(cat " +
                         shell_word(pid) + ") && sleep 0.5")
                            .c_str()),
            0);
  ASSERT_EQ(std::system(("kill -TERM $(cat " + shell_word(pid) + ")").c_str()), 0);
  for (int k = 0; k < 1200 && read(status).empty(); ++k) ::usleep(50000);
  EXPECT_EQ(std::atoi(read(status).c_str()), 128 + SIGTERM) << read(log);
  EXPECT_NE(read(log).find("stopped by signal 15"), std::string::npos) << read(log);
  // The path holds a space: the command to copy names it as one shell word.
  EXPECT_NE(read(log).find("continue with powderflow run --restart " + shell_word(out) + "\n"),
            std::string::npos)
      << read(log);
  const std::string summary = read(report);
  const auto paused_at = summary.find(" s, of it ");
  ASSERT_NE(paused_at, std::string::npos) << summary;
  EXPECT_NEAR(std::atof(summary.c_str() + paused_at + 10), 3.0, 0.5) << summary;
  EXPECT_NE(summary.find(" s paused (SIGSTOP))\n  particle-steps/s: "), std::string::npos) << summary;
  EXPECT_NE(summary.find("(mobile particles, while it ran)"), std::string::npos) << summary;
  {
    const io::H5mdReader reader(out.string());
    ASSERT_GT(reader.num_frames(), 0u);
    EXPECT_EQ(reader.read_checkpoint().frame.step, reader.steps().back()) << "a checkpoint at the last frame";
  }
  EXPECT_EQ(std::system((shell_word(POWDERFLOW_BINARY) + " run --restart " + shell_word(out) +
                         " --quiet --set run.duration=0.0001 > /dev/null 2>&1")
                            .c_str()),
            0)
      << "continues (here: nothing left to run at the shorter duration)";
  fs::remove_all(dir);
}

// run.after_steady: the flow ends that long after the recorded steady-state
// start, with a last frame there, instead of running to run.duration.
TEST(ChuteRun, AfterSteadyEndsTheFlowAtTheEndOfTheAveragingWindow) {
  omp_set_num_threads(1);
  const fs::path dir = temp_dir();
  io::Scene scene = tiny_run_scene();
  scene.duration = 0.05;
  scene.steady_tolerance = 0.9;  // any sampled energy passes: steady after one window
  scene.steady_blocks = 1;
  scene.after_steady = 0.00237;
  RunOptions options;
  options.output = (dir / "after.h5").string();
  options.overwrite = true;
  const RunSummary summary = run_chute(scene, options);
  ASSERT_TRUE(summary.steady_state_time);
  const double end = *summary.steady_state_time + scene.after_steady;
  EXPECT_NEAR(summary.final_time, end, 0.5 * scene.time_step + 1e-12);
  EXPECT_LT(summary.final_time, 0.5 * scene.duration);
  {
    const io::H5mdReader reader(options.output);
    EXPECT_NEAR(reader.read_frame(reader.num_frames() - 1).time, summary.final_time, 1e-12)
        << "a last frame at the end";
    EXPECT_EQ(reader.steady_state_time(), summary.steady_state_time);
  }

  // Continuing the finished window into a new file is refused, naming run.after_steady.
  expect_nothing_to_run(options.output, dir / "again.h5", "run.after_steady = 0.00237 tau");

  scene.after_steady = 0.0;  // off: the whole duration
  scene.duration = 0.004;
  EXPECT_NEAR(run_chute(scene, options).final_time, scene.duration, 1e-12);
  fs::remove_all(dir);
}

TEST(ChuteRun, InstabilityStopsTheRunAndLeavesAValidFileWithoutNaN) {
  omp_set_num_threads(1);
  const fs::path dir = temp_dir();
  io::Scene scene = tiny_run_scene();
  scene.time_step = 10.0 * Engine(scene, build_chute(scene)).timestep_report().stable_dt;
  scene.settle_time = 0.0;
  scene.duration = 5.0;
  scene.output_interval = 20 * scene.time_step;
  RunOptions options;
  options.output = (dir / "unstable.h5").string();
  options.overwrite = true;
  try {
    run_chute(scene, options);
    FAIL() << "expected a StabilityError";
  } catch (const StabilityError& e) {
    EXPECT_NE(std::string(e.what()).find("suggested stable time step"), std::string::npos);
  }
  const io::H5mdReader reader(options.output);
  ASSERT_GT(reader.num_frames(), 1u) << "frames before the instability are kept";
  for (std::size_t k = 0; k < reader.num_frames(); ++k) {
    const io::Frame f = reader.read_frame(k);
    for (const auto* v : {&f.particles.x, &f.particles.y, &f.particles.z, &f.particles.vx, &f.particles.vy,
                          &f.particles.vz}) {
      for (double c : *v) ASSERT_TRUE(std::isfinite(c)) << "frame " << k;
    }
  }
  fs::remove_all(dir);
}

// /observables/drain_crossings holds, at every frame, how many mobile
// particles have crossed the drain plane so far, whether frozen there (leave)
// or re-inserted above the flow (recycle): the engine's own counts, stepped
// alongside. Four lubricant spheres are shot down through the bed's holes and
// the run continues from that state's checkpoint.
TEST(ChuteRun, TheTrajectoryCountsDrainPlaneCrossings) {
  omp_set_num_threads(1);
  const fs::path dir = temp_dir();
  for (const io::DrainFate fate : {io::DrainFate::kLeave, io::DrainFate::kRecycle}) {
    SCOPED_TRACE(fate == io::DrainFate::kLeave ? "leave" : "recycle");
    io::Scene s = tiny_run_scene();
    s.bed_backing_wall = false;
    s.bed_drain_depth = 0.0;
    s.bed_drain = fate;
    s.duration = 0.04;  // the shots cross z = -0.5 between 0.017 and 0.025 tau
    s.output_interval = 0.002;
    io::Frame start = build_chute(s);
    test::append_particles(start, test::lubricant_at({{1.0, 1.0, 0.0, -20.0},
                                                      {2.0, 1.0, 0.0, -20.0},
                                                      {1.0, 2.0, 0.0, -25.0},
                                                      {2.0, 2.0, 0.0, -30.0}}));
    Engine reference(s, start);
    reference.start_flow();
    const std::string shots = (dir / "shots.h5").string();
    {
      io::H5mdWriterOptions o = io::H5mdWriterOptions::from_scene(s);
      o.overwrite = true;
      io::H5mdWriter w(shots, s, reference.frame(), o);
      w.write_checkpoint(reference.checkpoint());
    }
    RunOptions options;
    options.output = (dir / "crossings.h5").string();
    options.overwrite = true;
    std::vector<RunProgress> reports;
    options.progress = [&reports](const RunProgress& p) { reports.push_back(p); };
    continue_chute_into(shots, options);

    const io::H5mdReader r(options.output);
    const auto crossings = r.drain_crossings();
    ASSERT_TRUE(crossings.has_value());
    EXPECT_EQ(crossings->step, r.kinetic_energy().step);
    ASSERT_EQ(crossings->value.size(), r.num_frames());
    // The progress reports (what a run's log line shows) carry the engine's counts at their step.
    std::size_t next_report = 0;
    const auto check_reports_to = [&](std::int64_t step) {
      for (; next_report < reports.size() && reports[next_report].step <= step; ++next_report) {
        const RunProgress& p = reports[next_report];
        while (reference.step_count() < p.step) reference.step();
        ASSERT_EQ(p.drained, reference.num_drained()) << "report at step " << p.step;
        ASSERT_EQ(p.recycled, reference.num_recycled()) << "report at step " << p.step;
      }
    };
    for (std::size_t k = 0; k < crossings->value.size(); ++k) {
      check_reports_to(crossings->step[k]);
      while (reference.step_count() < crossings->step[k]) reference.step();
      ASSERT_EQ(crossings->value[k], static_cast<double>(reference.num_drained() + reference.num_recycled()))
          << "sample " << k << " at t = " << crossings->time[k];
    }
    check_reports_to(reference.step_count());
    EXPECT_EQ(next_report, reports.size()) << "a report after the last frame";
    EXPECT_EQ(crossings->value.front(), 0.0);
    EXPECT_GE(crossings->value.back(), 4.0) << "the four shots, and any of the fill";
    EXPECT_EQ(fate == io::DrainFate::kLeave ? reference.num_recycled() : reference.num_drained(), 0u);
    ASSERT_GE(reports.size(), 2u);
    EXPECT_EQ(drain_counts_text(reports.front()), "") << "nothing has crossed at the start";
    const RunProgress& last = reports.back();
    EXPECT_EQ(drain_counts_text(last), fate == io::DrainFate::kLeave
                                           ? "  drained " + std::to_string(last.drained)
                                           : "  recycled " + std::to_string(last.recycled));
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace powderflow::sim
