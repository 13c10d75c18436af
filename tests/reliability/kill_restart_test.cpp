// Fault (1): `powderflow run` SIGKILLed at random moments leaves a trajectory
// that opens with every flushed frame, and `run --restart` continues it to the
// same final state, bit for bit, as a run that was never interrupted.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <map>
#include <random>
#include <vector>

#include "io/h5md_reader.h"
#include "tests/reliability/run_program.h"

namespace powderflow::reliability {
namespace {

std::vector<std::string> run_args(const std::string& output) {
  std::vector<std::string> args{"run", demo_scene(), "-o", output, "--threads", "1", "--quiet"};
  const auto extra = short_demo_overrides();
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

// Position, velocity and angular velocity identical to the last bit.
::testing::AssertionResult same_state(const io::Frame& a, const io::Frame& b) {
  const auto& p = a.particles;
  const auto& q = b.particles;
  if (p.id != q.id) return ::testing::AssertionFailure() << "particle ids differ";
  const std::pair<const std::vector<double>*, const std::vector<double>*> columns[] = {
      {&p.x, &q.x}, {&p.y, &q.y}, {&p.z, &q.z}, {&p.vx, &q.vx}, {&p.vy, &q.vy},
      {&p.vz, &q.vz}, {&p.wx, &q.wx}, {&p.wy, &q.wy}, {&p.wz, &q.wz}};
  for (const auto& [u, v] : columns) {
    if (!same_bits(*u, *v)) return ::testing::AssertionFailure() << "state differs at step " << a.step;
  }
  return ::testing::AssertionSuccess();
}

TEST(KillRestart, KilledRunsReopenAndRestartToTheUninterruptedState) {
  ScratchDir dir("kill_restart");
  const std::string reference = dir.file("reference.h5");
  const ProgramResult full = run_program(run_args(reference));
  ASSERT_EQ(full.exit_code, 0) << full.output;
  const io::H5mdReader ref(reference);
  ASSERT_GE(ref.num_frames(), 5u);
  std::map<std::int64_t, io::Frame> ref_frames;
  for (std::size_t k = 0; k < ref.num_frames(); ++k) {
    io::Frame f = ref.read_frame(k);
    ref_frames.emplace(f.step, std::move(f));
  }
  const io::Frame ref_last = ref.read_frame(ref.num_frames() - 1);

  // Kill moments: four spread over the run's wall time (filling included), with
  // a random jitter so each run of the test tries new moments. On a loaded
  // machine a run's wall time varies several-fold, and all four may land in the
  // filling (no checkpoint yet) or after the end: then the next kills bisect
  // between the latest too early and the earliest too late until one lands
  // after a checkpoint.
  std::mt19937 rng(std::random_device{}());
  std::uniform_real_distribution<double> jitter(-0.08, 0.08);
  int restarted = 0;
  const double full_ms = full.seconds * 1000.0;
  const double fractions[] = {0.25, 0.5, 0.7, 0.9};
  double too_early = 0, too_late = INFINITY;  // ms
  for (int attempt = 0; attempt < 12 && (attempt < 4 || restarted == 0); ++attempt) {
    double ms = 0;
    if (attempt < 4) {
      ms = std::clamp(fractions[attempt] + jitter(rng), 0.05, 0.97) * full_ms;
    } else if (std::isfinite(too_late)) {
      ms = 0.5 * (too_early + too_late);
    } else {
      ms = too_early + 0.5 * full_ms;  // every kill so far too early: a slower machine
    }
    const std::string path = dir.file("killed_" + std::to_string(attempt) + ".h5");
    ProgramOptions kill;
    kill.kill_after = std::chrono::milliseconds(static_cast<long>(ms));
    const ProgramResult killed = run_program(run_args(path), kill);
    SCOPED_TRACE("killed after " + std::to_string(kill.kill_after.count()) + " ms of " +
                 std::to_string(full.seconds) + " s");
    if (killed.exit_code == 0) {  // finished before the kill (machine was fast)
      too_late = std::min(too_late, ms);
      continue;
    }
    ASSERT_EQ(killed.signal, SIGKILL) << killed.output;
    if (!std::filesystem::exists(path)) {  // killed before the file was created
      too_early = std::max(too_early, ms);
      continue;
    }
    const std::vector<std::string> restart_args{"run", "--restart", path, "--threads", "1", "--quiet"};
    try {
      const io::H5mdReader probe(path);
    } catch (const std::exception&) {
      // Killed while the file was being created, before its first flush: no
      // frame was promised, and a restart must name the file and fail.
      const ProgramResult cont = run_program(restart_args);
      EXPECT_NE(cont.exit_code, 0) << cont.output;
      EXPECT_NE(cont.output.find(path), std::string::npos) << cont.output;
      too_early = std::max(too_early, ms);
      continue;
    }

    std::size_t frames_before = 0;
    bool has_checkpoint = false;
    {
      // Every flushed frame opens and equals the uninterrupted run's frame.
      const io::H5mdReader reader(path);
      frames_before = reader.num_frames();
      has_checkpoint = reader.has_checkpoint();
      for (std::size_t k = 0; k < frames_before; ++k) {
        const io::Frame frame = reader.read_frame(k);
        ASSERT_TRUE(ref_frames.count(frame.step)) << "frame at step " << frame.step;
        EXPECT_TRUE(same_state(frame, ref_frames.at(frame.step)));
      }
    }
    const ProgramResult cont = run_program(restart_args);
    if (!has_checkpoint) {
      // Killed while filling: nothing to continue from, and it must say so.
      EXPECT_NE(cont.exit_code, 0) << cont.output;
      EXPECT_NE(cont.output.find(path), std::string::npos) << cont.output;
      too_early = std::max(too_early, ms);
      continue;
    }
    ASSERT_EQ(cont.exit_code, 0) << command_text(restart_args) << "\n" << cont.output;
    const io::H5mdReader reader(path);
    EXPECT_GE(reader.num_frames(), frames_before);
    EXPECT_EQ(reader.steps(), ref.steps());
    EXPECT_TRUE(same_state(reader.read_frame(reader.num_frames() - 1), ref_last));
    ++restarted;
  }
  // One restart from a checkpoint is the least this test must have seen.
  EXPECT_GE(restarted, 1);
}

}  // namespace
}  // namespace powderflow::reliability
