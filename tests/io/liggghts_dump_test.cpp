#include "io/liggghts_dump.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "tests/io/h5md_test_frames.h"

namespace powderflow::io {
namespace {

const std::string kDataDir = std::string(POWDERFLOW_SOURCE_DIR) + "/tests/data/liggghts/";

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// This process's folder for the edited dumps, removed when it exits.
const test::TempDir& scratch() {
  static const test::TempDir dir("dump_test");
  return dir;
}

std::string write_temp(const std::string& name, const std::string& text) {
  const auto path = scratch().file(name);
  std::ofstream(path) << text;
  return path;
}

// Written by LIGGGHTS 3.8 from tests/data/liggghts/in.tiny: 5 atoms, steps 0..300 every 100.
TEST(LiggghtsDump, ReadsTheRealDumpInHeaderColumnOrder) {
  LiggghtsDumpOptions options;
  options.time_step = 1e-4;  // the deck's timestep
  const auto frames = read_liggghts_dump(kDataDir + "dump.tiny", options);
  ASSERT_EQ(frames.size(), 4u);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const auto& f = frames[k];
    EXPECT_EQ(f.step, static_cast<std::int64_t>(100 * k));
    EXPECT_NEAR(f.time, 0.01 * static_cast<double>(k), 1e-15);
    EXPECT_EQ(f.box.periodic, (std::array<bool, 3>{true, true, false}));
    EXPECT_EQ(f.box.lo, (std::array<double, 3>{0, 0, 0}));
    EXPECT_EQ(f.box.hi, (std::array<double, 3>{4, 4, 4}));
    EXPECT_TRUE(f.has_angular_velocity);
    const auto& p = f.particles;
    ASSERT_EQ(p.size(), 5u);
    EXPECT_EQ(p.id, (std::vector<std::int64_t>{1, 2, 3, 4, 5}));
    // Inferred species: the frozen bulk-size sphere on the floor is bed.
    EXPECT_EQ(p.species, (std::vector<std::int32_t>{kBed, kBulk, kLubricant, kLubricant, kLubricant}));
    EXPECT_EQ(p.radius[0], 0.5);
    EXPECT_EQ(p.radius[4], 0.05);
    // Mass from the default densities (no mass column): bulk 6/pi -> m = 1.
    EXPECT_NEAR(p.mass[1], 1.0, 1e-14);
    EXPECT_NEAR(p.mass[4], 1e-3 / 2.4, 1e-15);
    // Atom 5 is in free flight from (1, 1, 2.3) with v = (0, -0.1, 0) under
    // g = 1 along (0.4067, 0, -0.9135), which LIGGGHTS normalises; velocity
    // Verlet is exact for a constant force.
    const double norm = std::hypot(0.4067, 0.9135), gx = 0.4067 / norm, gz = -0.9135 / norm;
    const double t = 0.01 * static_cast<double>(k);
    EXPECT_NEAR(p.x[4], 1 + 0.5 * gx * t * t, 1e-12);
    EXPECT_NEAR(p.y[4], 1 - 0.1 * t, 1e-12);
    EXPECT_NEAR(p.z[4], 2.3 + 0.5 * gz * t * t, 1e-12);
    EXPECT_NEAR(p.vx[4], gx * t, 1e-12);
    EXPECT_NEAR(p.vz[4], gz * t, 1e-12);
    EXPECT_EQ(p.x[0], 1.0);  // the frozen sphere stays put
    EXPECT_EQ(p.vz[0], 0.0);
  }
}

TEST(LiggghtsDump, GzipAndSpeciesMapGiveTheSameFrames) {
  LiggghtsDumpOptions options;
  options.species_of_type = parse_species_map("1=bulk,2=lubricant,3=bed");
  const auto plain = read_liggghts_dump(kDataDir + "dump.tiny", options);
  const auto gz = read_liggghts_dump(kDataDir + "dump.tiny.gz", options);
  ASSERT_EQ(plain.size(), gz.size());
  for (std::size_t k = 0; k < plain.size(); ++k) {
    EXPECT_EQ(plain[k].particles.x, gz[k].particles.x);
    EXPECT_EQ(plain[k].particles.vz, gz[k].particles.vz);
    EXPECT_EQ(plain[k].particles.species,
              (std::vector<std::int32_t>{kBed, kBulk, kLubricant, kLubricant, kLubricant}));
  }
  EXPECT_EQ(first_liggghts_timestep(kDataDir + "dump.tiny.gz"), 0);
}

TEST(LiggghtsDump, SpeciesMapErrors) {
  EXPECT_THROW(parse_species_map("1=bulk,2"), std::runtime_error);
  EXPECT_THROW(parse_species_map("x=bulk"), std::runtime_error);
  EXPECT_THROW(parse_species_map("1=sand"), std::runtime_error);
  EXPECT_THROW(parse_species_map("1=bulk,1=bed"), std::runtime_error);
  LiggghtsDumpOptions options;
  options.species_of_type = parse_species_map("1=bulk,2=lubricant");
  try {
    read_liggghts_dump(kDataDir + "dump.tiny", options);
    FAIL() << "type 3 is not mapped";
  } catch (const LiggghtsDumpError& e) {
    EXPECT_NE(std::string(e.what()).find("atom type 3"), std::string::npos) << e.what();
  }
}

// Replaces the first occurrence of `from` in the real dump.
std::string edited(const std::string& from, const std::string& to) {
  std::string text = read_text(kDataDir + "dump.tiny");
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos);
  return text.replace(at, from.size(), to);
}

void expect_error_at(const std::string& path, std::int64_t line, const std::string& fragment) {
  try {
    read_liggghts_dump(path);
    FAIL() << "no error for " << fragment;
  } catch (const LiggghtsDumpError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.file(), path);
    const std::string what = e.what();
    EXPECT_NE(what.find(path + ":" + std::to_string(line) + ":"), std::string::npos) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
  }
}

TEST(LiggghtsDump, SkipsLammpsUnitsAndTimeItems) {
  const auto path = write_temp(
      "time", edited("ITEM: TIMESTEP\n100\n", "ITEM: UNITS\nlj\nITEM: TIME\n0.01\nITEM: TIMESTEP\n100\n"));
  const auto frames = read_liggghts_dump(path);
  ASSERT_EQ(frames.size(), 4u);
  EXPECT_EQ(frames[1].step, 100);
}

TEST(LiggghtsDump, MalformedLinesNameFileAndLine) {
  // Line 12 is atom 3 of the first frame.
  expect_error_at(
      write_temp("nonnumeric", edited("0.050000000000000003 3 2 0.25", "0.050000000000000003 3 2 fast")), 12,
      "expected a number for vx, found 'fast'");
  expect_error_at(
      write_temp("columns", edited("0.050000000000000003 3 2 0.25 0 0 ", "0.050000000000000003 3 2 0.25 0 ")),
      12, "expected 12 values per atom line, found 11");
  expect_error_at(write_temp("missing", edited("ITEM: ATOMS radius id", "ITEM: ATOMS size id")), 9,
                  "missing required column(s): radius");
  expect_error_at(write_temp("item", edited("ITEM: NUMBER OF ATOMS", "ITEM: ATOM COUNT")), 3,
                  "expected 'ITEM: NUMBER OF ATOMS'");
  expect_error_at(write_temp("triclinic", edited("BOX BOUNDS pp pp ff", "BOX BOUNDS xy xz yz pp pp ff")), 5,
                  "triclinic");
  expect_error_at(write_temp("scaled", edited(" x y z ", " xs ys zs ")), 9, "scaled coordinates");
  expect_error_at(write_temp("nan", edited("1 1 0.5 0 0 0", "1 1 nan 0 0 0")), 10, "not finite");
}

TEST(LiggghtsDump, TruncatedLastFrameIsDroppedWithAWarning) {
  const std::string text = read_text(kDataDir + "dump.tiny");
  // Cut inside the 4th frame's atoms (mid-line), and right after its ATOMS header.
  const auto last = text.rfind("ITEM: ATOMS");
  for (const std::size_t cut : {text.size() - 40, text.find('\n', last) + 1}) {
    const auto path = write_temp("truncated", text.substr(0, cut));
    LiggghtsDumpReader reader(path);
    Frame f;
    int n = 0;
    while (reader.next(f)) ++n;
    EXPECT_EQ(n, 3);
    EXPECT_NE(reader.truncation_warning().find("timestep 300"), std::string::npos)
        << reader.truncation_warning();
    EXPECT_NE(reader.truncation_warning().find("dropped"), std::string::npos);
    EXPECT_FALSE(reader.next(f));
  }
  // A complete file has no warning.
  LiggghtsDumpReader whole(kDataDir + "dump.tiny");
  Frame f;
  while (whole.next(f)) {
  }
  EXPECT_TRUE(whole.truncation_warning().empty());
}

TEST(LiggghtsDump, TruncatedGzipIsDroppedToo) {
  const std::string text = read_text(kDataDir + "dump.tiny");
  const auto gz_path = scratch().file("cut.gz");
  gzFile out = gzopen(gz_path.c_str(), "wb");
  ASSERT_NE(out, nullptr);
  gzwrite(out, text.data(), static_cast<unsigned>(text.size()));
  gzclose(out);
  // Chop the compressed stream: the tail (and the gzip trailer) are lost.
  const auto size = std::filesystem::file_size(gz_path);
  std::filesystem::resize_file(gz_path, size - 60);
  LiggghtsDumpReader reader(gz_path);
  Frame f;
  int n = 0;
  while (reader.next(f)) ++n;
  EXPECT_GE(n, 1);
  EXPECT_LT(n, 4);
  EXPECT_FALSE(reader.truncation_warning().empty());
}

TEST(LiggghtsDump, MissingFile) {
  EXPECT_THROW(LiggghtsDumpReader("/nonexistent/dump.x"), LiggghtsDumpError);
}

}  // namespace
}  // namespace powderflow::io
