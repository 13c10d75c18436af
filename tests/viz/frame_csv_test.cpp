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
  EXPECT_EQ(csv.key(), FrameCsv::Key::kFrame);
  const io::Frame frame = testing::make_frame({{0, 0, 0, 0.5, io::kBulk},
                                               {1, 0, 0, 0.05, io::kLubricant},
                                               {2, 0, 0, 0.5, io::kBulk},
                                               {3, 0, 0, 0.5, io::kBulk}});
  const auto f0 = csv.rows(0, frame);
  ASSERT_EQ(f0[0].size(), 3u);
  EXPECT_EQ(f0[0][2], 12);
  EXPECT_EQ(f0[1][2], 1.0);
  const auto f1 = csv.rows(1, frame);
  ASSERT_EQ(f1[0].size(), 2u);
  EXPECT_EQ(f1[1][1], 0.125);
  EXPECT_TRUE(csv.rows(7, frame)[0].empty());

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
  EXPECT_EQ(csv.key(), FrameCsv::Key::kNone);
  const io::Frame frame = testing::make_frame({{0, 0, 0, 0.5, io::kBulk}});
  EXPECT_EQ(csv.rows(0, frame)[1], (std::vector<double>{6, 2}));
  EXPECT_EQ(csv.rows(5, frame)[1], (std::vector<double>{6, 2}));
  fs::remove(path);
}

TEST(FrameCsv, MatchesFramesByStepOrByPrintedTime) {
  io::Frame frame = testing::make_frame({{0, 0, 0, 0.5, io::kBulk}});
  frame.step = 123456;
  frame.time = 1234.5678912345;  // written with 10 significant digits below
  const auto by_step = write_file("step.csv", "step,id,coverage\n100,10,0.5\n123456,10,0.75\n");
  const FrameCsv steps(by_step, {"id", "coverage"});
  EXPECT_EQ(steps.key(), FrameCsv::Key::kStep);
  EXPECT_EQ(steps.rows(99, frame)[1], (std::vector<double>{0.75}));  // the index is not used
  // coverage_particles.csv of powderflow analyze: time,id,coverage,n_caps.
  const auto by_time =
      write_file("time.csv", "time,id,coverage,n_caps\n1234.567891,10,0.25,3\n1234.6,10,0.5,4\n");
  const FrameCsv times(by_time, {"id", "coverage"});
  EXPECT_EQ(times.key(), FrameCsv::Key::kTime);
  EXPECT_EQ(times.rows(0, frame)[1], (std::vector<double>{0.25}));
  frame.time = 1234.58;  // no row within 1e-8 relative
  EXPECT_TRUE(times.rows(0, frame)[1].empty());
  fs::remove(by_step);
  fs::remove(by_time);
}

TEST(ContactCsv, ReadsTheAnalysisPairListKeepingOnlyOverlaps) {
  // contacts/contacts_STEP.csv of powderflow analyze --contacts: near misses
  // within the gap tolerance have overlap = 0.
  const auto path = write_file("contacts.csv",
                               "id_i,id_j,species_i,species_j,gap,overlap\n"
                               "10,11,bulk,lubricant,-1e-06,1\n"
                               "10,12,bulk,bulk,0.002,0\n"
                               "11,12,lubricant,bulk,-3e-05,1\n");
  const io::Frame frame = testing::make_frame({{0, 0, 0, 0.5, io::kBulk}});
  const auto pairs = ContactCsv(path).pairs(0, frame);
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[1].id_i, 11);
  EXPECT_EQ(pairs[1].id_j, 12);
  EXPECT_EQ(pairs[1].gap, -3e-05);
  const auto plain = write_file("plain.csv", "frame,i,j\n0,10,11\n1,11,12\n");
  const auto frame1 = ContactCsv(plain).pairs(1, frame);
  ASSERT_EQ(frame1.size(), 1u);
  EXPECT_EQ(frame1[0].id_i, 11);
  EXPECT_TRUE(std::isnan(frame1[0].gap));
  const auto bad = write_file("bad_contacts.csv", "a,b\n1,2\n");
  EXPECT_THROW(ContactCsv{bad}, std::runtime_error);
  fs::remove(path);
  fs::remove(plain);
  fs::remove(bad);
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
    csv.rows(0, testing::make_frame({{0, 0, 0, 0.5, io::kBulk}}));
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
