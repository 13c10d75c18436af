#include "viz/frame_csv.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "tests/viz/test_frames.h"

namespace powderflow::viz {
namespace {

namespace fs = std::filesystem;

fs::path write_file(const std::string& name, const std::string& text) {
  const fs::path p =
      fs::temp_directory_path() / ("powderflow_csv_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(p) << text;
  return p;
}

TEST(FrameCsv, ReadsOneFrameAtATimeByHeaderNames) {
  // Columns in any order, extra columns ignored, frames not contiguous,
  // comments and a missing final newline.
  const auto path = write_file("coverage.csv",
                               "# per-particle coverage\n"
                               "id,extra,frame,coverage\n"
                               "10,x,0,0.5\n"
                               "11,y,0,nan\n"
                               "10,x,1,0.25\n"
                               "12,z,0,1.0\n"
                               "11,y,1,0.125");
  const FrameCsv csv(path, {"id", "coverage"});
  EXPECT_TRUE(csv.has_frame_column());
  const auto f0 = csv.rows(0);
  ASSERT_EQ(f0[0].size(), 3u);
  EXPECT_EQ(f0[0][2], 12);
  EXPECT_EQ(f0[1][2], 1.0);
  const auto f1 = csv.rows(1);
  ASSERT_EQ(f1[0].size(), 2u);
  EXPECT_EQ(f1[1][1], 0.125);
  EXPECT_TRUE(csv.rows(7)[0].empty());

  const io::Frame frame = testing::make_frame({{0, 0, 0, 0.5, io::kBulk},
                                               {1, 0, 0, 0.05, io::kLubricant},
                                               {2, 0, 0, 0.5, io::kBulk},
                                               {3, 0, 0, 0.5, io::kBulk}});
  const auto values = particle_values(csv, 1, frame);  // ids 10..13
  EXPECT_EQ(values[0], 0.25);
  EXPECT_EQ(values[1], 0.125);
  EXPECT_TRUE(std::isnan(values[2]));
  EXPECT_TRUE(std::isnan(values[3]));
  fs::remove(path);
}

TEST(FrameCsv, WithoutFrameColumnRowsApplyToEveryFrame) {
  const auto path = write_file("static.csv", "id,coordination\n10,6\n11,2\n");
  const FrameCsv csv(path, {"id", "coordination"});
  EXPECT_FALSE(csv.has_frame_column());
  EXPECT_EQ(csv.rows(0)[1], (std::vector<double>{6, 2}));
  EXPECT_EQ(csv.rows(5)[1], (std::vector<double>{6, 2}));
  fs::remove(path);
}

TEST(FrameCsv, ErrorsNameFileLineAndColumn) {
  const auto missing = write_file("missing.csv", "frame,id,coordination\n0,1,2\n");
  try {
    FrameCsv(missing, {"id", "coverage"});
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("coverage"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(missing.string()), std::string::npos) << e.what();
  }
  const auto bad = write_file("bad.csv", "frame,id,coverage\n0,1,0.5\n0,2,half\n");
  const FrameCsv csv(bad, {"id", "coverage"});
  try {
    csv.rows(0);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(":3:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("half"), std::string::npos) << e.what();
  }
  EXPECT_THROW(FrameCsv("/nonexistent/file.csv", {"id"}), std::runtime_error);
  fs::remove(missing);
  fs::remove(bad);
}

}  // namespace
}  // namespace powderflow::viz
