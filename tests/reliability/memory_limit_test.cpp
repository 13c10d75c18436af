// Limits: a scene too large for the machine is refused up front from
// sim::estimate_memory (never an out-of-memory kill), and the estimate is an
// upper bound of the real peak RSS, measured on two sizes.
#include <gtest/gtest.h>

#include <filesystem>

#include "io/scene.h"
#include "sim/memory_estimate.h"
#include "tests/reliability/run_program.h"

namespace powderflow::reliability {
namespace {

std::vector<std::string> sized_run(const std::string& out, std::int64_t bulk) {
  // A 20 x 20 box keeps the fill a few layers deep; two steps of filling and
  // two of flow: allocation is done at the first force evaluation.
  return {"run", demo_scene(), "-o", out, "--quiet", "--threads", "1",
          "--set", "bulk.count=" + std::to_string(bulk), "--set", "box.length_x=20",
          "--set", "box.length_y=20", "--set", "fill.settle_time=0.0002", "--set", "run.duration=0.0002",
          "--set", "run.output_interval=0.0001"};
}

io::Scene sized_scene(std::int64_t bulk) {
  return io::read_scene(demo_scene(), {"bulk.count=" + std::to_string(bulk), "box.length_x=20", "box.length_y=20"});
}

TEST(MemoryLimit, EstimateBoundsTheMeasuredPeakRss) {
  ScratchDir dir("memory");
  const std::int64_t small = 500, large = 3000;
  const ProgramResult a = run_program(sized_run(dir.file("small.h5"), small));
  const ProgramResult b = run_program(sized_run(dir.file("large.h5"), large));
  ASSERT_EQ(a.exit_code, 0) << a.output;
  ASSERT_EQ(b.exit_code, 0) << b.output;
  const sim::MemoryEstimate ea = sim::estimate_memory(sized_scene(small));
  const sim::MemoryEstimate eb = sim::estimate_memory(sized_scene(large));
  const double rss_a = 1024.0 * static_cast<double>(a.max_rss_kib);
  const double rss_b = 1024.0 * static_cast<double>(b.max_rss_kib);
  const double measured_per_particle = (rss_b - rss_a) / static_cast<double>(eb.particles - ea.particles);
  std::cout << "peak RSS " << rss_a / 1048576 << " MiB (" << ea.particles << " particles), " << rss_b / 1048576
            << " MiB (" << eb.particles << "): " << measured_per_particle << " bytes/particle measured, "
            << eb.bytes_per_particle << " estimated\n";
  // An upper estimate, but not so loose that it refuses scenes that would fit.
  EXPECT_GE(eb.bytes_per_particle, measured_per_particle);
  EXPECT_LE(eb.bytes_per_particle, 3.0 * measured_per_particle);
  EXPECT_GE(ea.total_bytes, rss_a);
  EXPECT_GE(eb.total_bytes, rss_b);
}

TEST(MemoryLimit, HugeSceneIsRefusedUpFront) {
  ScratchDir dir("memory_huge");
  const std::string out = dir.file("huge.h5");
  const ProgramResult r = run_program(
      {"run", demo_scene(), "-o", out, "--quiet", "--set", "bulk.count=100000000"});
  EXPECT_EQ(r.signal, 0) << "killed: " << r.output;
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("needs an estimated"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("GiB of memory available"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(demo_scene()), std::string::npos) << r.output;
  EXPECT_LT(r.seconds, 10.0) << "the refusal must come before building the scene";
  EXPECT_LT(r.max_rss_kib, 512 * 1024) << "it allocated before refusing";
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(MemoryLimit, EstimateIsLinearInTheParticleCount) {
  const sim::MemoryEstimate one = sim::estimate_memory(sized_scene(1000));
  const sim::MemoryEstimate two = sim::estimate_memory(sized_scene(2000));
  // demo: 10 lubricant per bulk; 20 x 20 bed at pitch 1.
  EXPECT_EQ(one.particles, 400 + 1000 + 10000);
  EXPECT_EQ(two.particles, 400 + 2000 + 20000);
  EXPECT_DOUBLE_EQ(two.total_bytes - one.total_bytes, 11000 * one.bytes_per_particle);
}

}  // namespace
}  // namespace powderflow::reliability
