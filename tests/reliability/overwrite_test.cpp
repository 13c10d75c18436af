// Fault (3): an output that already exists is never replaced without --force,
// for every subcommand that writes files (the real program).
#include <gtest/gtest.h>

#include <filesystem>

#include "tests/reliability/run_program.h"
#include "tests/reliability/trajectory_fixture.h"

namespace powderflow::reliability {
namespace {

const std::string kSentinel = "precious results, not to be overwritten\n";

// Runs `args` with `existing` already present: must fail, name the file and
// leave it untouched.
void expect_refusal(const std::vector<std::string>& args, const std::string& existing) {
  write_text(existing, kSentinel);
  const ProgramResult r = run_program(args);
  SCOPED_TRACE(command_text(args));
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(existing), std::string::npos) << "the error must name the file:\n" << r.output;
  EXPECT_NE(r.output.find("--force"), std::string::npos) << "the error must say how to proceed:\n" << r.output;
  EXPECT_TRUE(read_text(existing) == kSentinel) << "the existing file was modified";
}

void expect_forced_replacement(std::vector<std::string> args, const std::string& existing) {
  args.push_back("--force");
  const ProgramResult r = run_program(args);
  SCOPED_TRACE(command_text(args));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(read_text(existing) != kSentinel) << "--force did not replace the file";
}

TEST(Overwrite, RunRefusesAnExistingTrajectory) {
  ScratchDir dir("overwrite_run");
  const std::string out = dir.file("run.h5");
  std::vector<std::string> args{"run", demo_scene(), "-o", out, "--quiet", "--set", "fill.settle_time=0.01",
                                "--set", "run.duration=0.01"};
  expect_refusal(args, out);
  expect_forced_replacement(args, out);
}

TEST(Overwrite, ExportLiggghtsRefusesAnExistingDeckOrDataFile) {
  ScratchDir dir("overwrite_liggghts");
  const std::vector<std::string> args{"export-liggghts", demo_scene(), "-o", dir.file("in.scene"), "--unsettled"};
  expect_refusal(args, dir.file("in.scene"));
  std::filesystem::remove(dir.file("in.scene"));
  expect_refusal(args, dir.file("data.scene"));
  expect_forced_replacement(args, dir.file("data.scene"));
}

TEST(Overwrite, ExportVtkRefusesExistingFiles) {
  ScratchDir dir("overwrite_vtk");
  const std::string& traj = demo_trajectory();
  const std::vector<std::string> args{"export-vtk", traj, "--out", dir.path()};
  expect_refusal(args, dir.file("particles.pvd"));
  std::filesystem::remove(dir.file("particles.pvd"));
  expect_refusal(args, dir.file("particles_000000.vtp"));
}

TEST(Overwrite, RenderRefusesAnExistingImage) {
  ScratchDir dir("overwrite_render");
  const std::vector<std::string> args{"render", demo_trajectory(), "--frame", "0", "-o", dir.file("snap.png"),
                                      "--size", "160x120"};
  expect_refusal(args, dir.file("snap.png"));
}

TEST(Overwrite, AnalyzeRefusesExistingResults) {
  ScratchDir dir("overwrite_analyze");
  const std::vector<std::string> args{"analyze", demo_trajectory(), "--out", dir.path(), "--all"};
  expect_refusal(args, dir.file("summary.json"));
}

}  // namespace
}  // namespace powderflow::reliability
