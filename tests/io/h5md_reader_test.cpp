#include "io/h5md_reader.h"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>
#include <regex>
#include <sstream>

#include "io/h5md_writer.h"
#include "io/shell_word.h"
#include "tests/io/h5md_test_frames.h"

namespace powderflow::io {
namespace {

using test::frame_difference;
using test::make_frame;

constexpr std::size_t kParticles = 120;
constexpr int kFrames = 20;

void write_trajectory(const std::string& path, int frames = kFrames) {
  H5mdWriterOptions o;
  o.compression = 1;
  H5mdWriter w(path, SceneRecord{"s.ini", "text", {}, "resolved"}, make_frame(kParticles, 0), o);
  for (int k = 0; k < frames; ++k) w.append(make_frame(kParticles, 10 * k));
}

// Expects H5mdReader(path) to fail with a message holding the path and
// `phrase`, and HDF5 to print nothing of its own.
void expect_open_error(const std::string& path, const std::string& phrase) {
  testing::internal::CaptureStderr();
  std::string message;
  try {
    H5mdReader r(path);
  } catch (const H5mdError& e) {
    message = e.what();
    EXPECT_EQ(e.path(), path);
  }
  const std::string stderr_text = testing::internal::GetCapturedStderr();
  ASSERT_FALSE(message.empty()) << "opened " << path << " without error";
  EXPECT_NE(message.find(path), std::string::npos) << message;
  EXPECT_NE(message.find(phrase), std::string::npos) << message;
  EXPECT_EQ(stderr_text, "") << "HDF5 printed its error stack";
}

TEST(H5mdReader, RandomAccessReturnsTheRequestedFrame) {
  test::TempDir dir("h5md_random");
  const std::string path = dir.file("run.h5");
  write_trajectory(path);
  H5mdReader r(path);
  ASSERT_EQ(r.num_frames(), static_cast<std::size_t>(kFrames));
  std::vector<int> order(kFrames);
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), std::mt19937(7));
  for (int k : order) {
    EXPECT_EQ(frame_difference(r.read_frame(k), make_frame(kParticles, 10 * k)), "") << k;
  }
  EXPECT_EQ(r.times().at(3), make_frame(kParticles, 30).time);
  EXPECT_THROW(r.read_frame(kFrames), H5mdError);
}

TEST(H5mdReader, RangeReadEqualsSingleReads) {
  test::TempDir dir("h5md_range");
  const std::string path = dir.file("run.h5");
  write_trajectory(path);
  H5mdReader r(path);
  const auto frames = r.read_frames(5, 7);
  ASSERT_EQ(frames.size(), 7u);
  for (int i = 0; i < 7; ++i) {
    EXPECT_EQ(frame_difference(frames[i], make_frame(kParticles, 10 * (5 + i))), "") << i;
  }
  EXPECT_TRUE(r.read_frames(kFrames, 0).empty());
  EXPECT_THROW(r.read_frames(15, 6), H5mdError);
}

TEST(H5mdReader, StaticDataAndBox) {
  test::TempDir dir("h5md_static");
  const std::string path = dir.file("run.h5");
  write_trajectory(path, 1);
  H5mdReader r(path);
  const Frame f = make_frame(kParticles, 0);
  EXPECT_EQ(r.ids(), f.particles.id);
  EXPECT_EQ(r.species(), f.particles.species);
  EXPECT_EQ(r.radii(), f.particles.radius);
  EXPECT_EQ(r.masses(), f.particles.mass);
  EXPECT_EQ(r.box().lo, f.box.lo);
  EXPECT_EQ(r.box().hi, f.box.hi);
  EXPECT_EQ(r.box().periodic, f.box.periodic);
  EXPECT_TRUE(r.has_angular_velocity());
  EXPECT_EQ(r.scene().resolved, "resolved");
}

TEST(H5mdReader, WithoutAngularVelocity) {
  test::TempDir dir("h5md_noang");
  const std::string path = dir.file("run.h5");
  Frame f = make_frame(9, 4);
  f.has_angular_velocity = false;
  {
    H5mdWriter w(path, SceneRecord{}, f, H5mdWriterOptions{});
    w.append(f);
  }
  H5mdReader r(path);
  EXPECT_FALSE(r.has_angular_velocity());
  EXPECT_EQ(frame_difference(r.read_frame(0), f), "");
}

TEST(H5mdReader, MissingFile) {
  test::TempDir dir("h5md_missing");
  expect_open_error(dir.file("nothing.h5"), "no such file");
}

TEST(H5mdReader, NotAnHdf5File) {
  test::TempDir dir("h5md_text");
  const std::string path = dir.file("run.h5");
  std::ofstream(path) << "step x y z\n0 1 2 3\n";
  expect_open_error(path, "not an HDF5 file");
}

TEST(H5mdReader, Hdf5ButNotH5md) {
  test::TempDir dir("h5md_plain");
  const std::string path = dir.file("plain.h5");
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  H5Gclose(H5Gcreate2(f, "particles", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  H5Fclose(f);
  expect_open_error(path, "not an H5MD trajectory");
}

TEST(H5mdReader, H5mdNotWrittenByPowderflow) {
  test::TempDir dir("h5md_foreign");
  const std::string path = dir.file("foreign.h5");
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  H5Gclose(H5Gcreate2(f, "h5md", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  H5Fclose(f);
  expect_open_error(path, "not written by powderflow");
}

TEST(H5mdReader, TruncatedFile) {
  test::TempDir dir("h5md_truncated");
  const std::string path = dir.file("run.h5"), cut = dir.file("cut.h5");
  write_trajectory(path);
  std::filesystem::copy_file(path, cut);
  std::filesystem::resize_file(cut, std::filesystem::file_size(path) / 2);
  expect_open_error(cut, "truncated");
}

TEST(H5mdReader, NewerMajorFormatVersion) {
  test::TempDir dir("h5md_newer");
  const std::string path = dir.file("run.h5");
  write_trajectory(path, 2);
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const hid_t a = H5Aopen(f, "powderflow_format_version", H5P_DEFAULT);
  const int newer[2] = {kTrajectoryFormatMajor + 1, 0};
  H5Awrite(a, H5T_NATIVE_INT, newer);
  H5Aclose(a);
  H5Fclose(f);
  expect_open_error(path, "newer than this build reads");
  EXPECT_THROW(H5mdWriter::open_append(path), H5mdError);
}

// Runs `powderflow info <path>`; returns stdout+stderr and sets the exit code.
std::string run_info(const std::string& path, int& exit_code) {
  const std::string command = io::shell_word(POWDERFLOW_BINARY) + " info " + io::shell_word(path) + " 2>&1";
  FILE* pipe = ::popen(command.c_str(), "r");
  std::string out;
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, pipe)) out.append(buf, n);
  const int status = ::pclose(pipe);
  exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

TEST(PowderflowInfo, SummarisesATrajectory) {
  test::TempDir dir("h5md_info");
  const std::string path = dir.file("run.h5");
  {
    H5mdWriterOptions o;
    o.compression = 1;
    H5mdWriter w(path, SceneRecord{"chute.ini", "[run]\n", {"run.duration=2"}, "[run]\nduration = 2\n"},
                 make_frame(kParticles, 0), o);
    // Frames every 0.05 tau from t = 0.
    for (int k = 0; k < 5; ++k) w.append(make_frame(kParticles, 50 * k));
    w.append_observables(0, 0.0, 3.0, 17);
    w.set_steady_state_time(0.125);
    w.write_checkpoint(test::make_checkpoint(kParticles, 200));
  }
  int code = -1;
  const std::string out = run_info(path, code);
  EXPECT_EQ(code, 0) << out;
  // make_frame assigns species i % 3 over 120 particles: 40 each; lubricant radius 0.05.
  // Whitespace in the table is layout, not content.
  for (const char* expected :
       {R"(particles: 120 \(values float64, deflate 1, with angular velocity\))", R"(bulk +40 )",
        R"(lubricant +40 +0\.05\n)", R"(bed +40 )",
        R"(frames: 5, t = 0 \.\. 0\.2 tau \(steps 0 \.\. 200\), output interval 0\.05 tau\n)",
        R"(drain-plane crossings: 17 by t = 0 tau\n)", R"(steady state: reached at t = 0\.125 tau)",
        R"(checkpoint: step 200, t = 0\.2 tau)", R"(overrides: run\.duration=2)",
        R"(# resolved scene parameters\n\[run\]\nduration = 2\n)"}) {
    EXPECT_TRUE(std::regex_search(out, std::regex(expected))) << "missing /" << expected << "/ in\n" << out;
  }
  const std::string bad = run_info(dir.file("missing.h5"), code);
  EXPECT_EQ(code, 1);
  EXPECT_NE(bad.find(dir.file("missing.h5") + ": no such file"), std::string::npos) << bad;
}

}  // namespace
}  // namespace powderflow::io
