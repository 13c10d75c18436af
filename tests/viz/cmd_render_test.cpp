// The render subcommand end to end: single frames, series, and errors.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "io/shell_word.h"
#include "tests/viz/image_probe.h"
#include "tests/viz/test_frames.h"
#include "viz/render.h"

namespace powderflow::viz {
namespace {

namespace fs = std::filesystem;
using io::shell_word;
using testing::ImageProbe;
using testing::make_frame;
using testing::moved;

int run(const std::string& args) {
  const std::string command = shell_word(POWDERFLOW_BINARY) + " render " + args + " >/dev/null";
  return WEXITSTATUS(std::system(command.c_str()));
}

class Render : public ::testing::Test {
 protected:
  void SetUp() override {
    // A space in the name: the commands must quote their paths.
    dir_ = fs::temp_directory_path() / ("powderflow render_cmd_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    // One bulk sphere moving +x by 1 d_p per frame.
    const io::Frame first =
        make_frame({{1.0, 1.0, 1.0, 0.5, io::kBulk}, {3.0, 1.0, 2.0, 0.25, io::kLubricant}});
    for (int k = 0; k < 3; ++k) frames_.push_back(moved(first, k * 1.0, 0, 1.0 + k));
    testing::write_trajectory(dir_ / "run.h5", frames_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
  std::vector<io::Frame> frames_;
};

TEST_F(Render, OneFrameWithCropAndSize) {
  // Without DISPLAY the program starts its own Xvfb.
  ASSERT_EQ(run("--frame 1 --crop 0:4,0:3 --size 400x300 --no-time -o " + shell_word(dir_ / "snap.png") +
                " " + shell_word(dir_ / "run.h5")),
            0);
  const ImageProbe image(dir_ / "snap.png");
  ASSERT_EQ(image.width(), 400);
  ASSERT_EQ(image.height(), 300);
  // Frame 1: bulk at x = 2 (moved 1 d_p), z = 1: 100 px per d_p.
  EXPECT_LT(image.distance(200, 100, kBulkBlue), 0.06) << image.describe(200, 100);
  EXPECT_LT(image.distance(100, 100, kBackgroundWhite), 1e-3) << image.describe(100, 100);
}

TEST_F(Render, SeriesIsNumberedFromOne) {
  ASSERT_EQ(run("--frames 0:3 --every 2 --size 200x150 -o " + shell_word(dir_ / "snap.png") + " " +
                shell_word(dir_ / "run.h5")),
            0);
  EXPECT_TRUE(fs::exists(dir_ / "snap_0001.png"));
  EXPECT_TRUE(fs::exists(dir_ / "snap_0002.png"));
  EXPECT_FALSE(fs::exists(dir_ / "snap_0003.png"));
}

TEST_F(Render, ColoursByCoverageFromTheAnalysisCsv) {
  // Frame 0: bulk (id 10) has coverage 1, the top of the blue-to-red scale;
  // the lubricant (id 11) has none and keeps its species colour.
  std::ofstream(dir_ / "coverage.csv") << "frame,id,coverage\n0,10,1.0\n1,10,0.0\n";
  ASSERT_EQ(run("--frame 0 --crop 0:4,0:3 --size 400x300 --color-by coverage --coverage " +
                shell_word(dir_ / "coverage.csv") + " --no-time --no-scale-bar -o " +
                shell_word(dir_ / "coverage.png") + " " + shell_word(dir_ / "run.h5")),
            0);
  const ImageProbe image(dir_ / "coverage.png");
  // The scene is the left (1 - kColorBarFraction) of the image; the crop is
  // width-limited there: x in [0, 4] spans it, centred at z = 1.5.
  const double scene = 400 * (1 - kColorBarFraction);
  const double per_dp = scene / 4;
  auto pixel = [&](double x, double z) {
    return std::array<int, 2>{static_cast<int>(std::lround(x * per_dp)),
                              static_cast<int>(std::lround(150 + (z - 1.5) * per_dp))};
  };
  const auto [bi, bj] = pixel(1.0, 1.0);
  EXPECT_LT(image.distance(bi, bj, {1, 0, 0}), 0.06) << image.describe(bi, bj);
  const auto [li, lj] = pixel(3.0, 2.0);
  EXPECT_LT(image.distance(li, lj, kLubricantYellow), 0.06) << image.describe(li, lj);
}

TEST_F(Render, BadOptionsFailWithAMessage) {
  const std::string traj = shell_word(dir_ / "run.h5");
  EXPECT_EQ(run(traj + " --size 400 2>/dev/null"), 1);
  EXPECT_EQ(run(traj + " --crop 1:0,0:1 2>/dev/null"), 1);
  EXPECT_EQ(run(traj + " --color-by coverage 2>/dev/null"), 1);
  EXPECT_EQ(run(traj + " --frame 9 2>/dev/null"), 1);
  EXPECT_EQ(run(shell_word(dir_ / "none.h5") + " 2>/dev/null"), 1);
}

}  // namespace
}  // namespace powderflow::viz
