// End-to-end: `powderflow analyze` on LIGGGHTS dumps with known answers.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "io/h5md_writer.h"
#include "io/json.h"
#include "io/scene.h"
#include "tests/apps/shell_program.h"

namespace powderflow {
namespace {

namespace fs = std::filesystem;
using apps_test::read_text;
using io::shell_word;
constexpr double kPi = std::numbers::pi;

apps_test::Scratch scratch(const std::string& name) { return {"analyze", name}; }

int analyze(const std::string& args, const fs::path& log) {
  return apps_test::powderflow("analyze " + args, log);
}

io::Json summary(const fs::path& dir) {
  return io::Json::parse(read_text(dir / "summary.json"), "summary.json");
}

double at(const io::Json& j, std::initializer_list<const char*> path) {
  const io::Json* v = &j;
  for (const char* key : path) {
    v = v->find(key);
    if (v == nullptr) throw std::runtime_error(std::string("summary has no ") + key);
  }
  return v->as_number();
}

// 60 frames of a 4 x 4 x 3 simple-cubic lattice (radius 0.5005, pitch 1):
// frames 0-9 move at v_x = 2, frames 10-59 at v_x = 1 (steady from t = 0.1).
// The last frame is cut short.
fs::path write_lattice_dump(const fs::path& dir) {
  std::ostringstream out;
  out.precision(17);
  for (int k = 0; k < 60; ++k) {
    out << "ITEM: TIMESTEP\n"
        << 1000 * k << "\nITEM: NUMBER OF ATOMS\n48\nITEM: BOX BOUNDS pp pp ff\n0 4\n0 4\n0 3\n"
        << "ITEM: ATOMS id type x y z vx vy vz radius\n";
    int id = 1;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j)
        for (int l = 0; l < 3; ++l) {
          out << id++ << " 1 " << i + 0.5 << " " << j + 0.5 << " " << l + 0.5 << " " << (k < 10 ? 2.0 : 1.0)
              << " 0 0 0.5005\n";
        }
  }
  out << "ITEM: TIMESTEP\n60000\nITEM: NUMBER OF ATOMS\n48\n";
  const auto path = dir / "lattice.dump";
  std::ofstream(path) << out.str();
  return path;
}

TEST(AnalyzeCommand, SteadyWindowContactsAndFlowRateOfALattice) {
  const auto dir = scratch("lattice");
  const auto dump = write_lattice_dump(dir);
  const auto out = dir / "out";
  ASSERT_EQ(analyze(shell_word(dump) + " --out " + shell_word(out) +
                        " --steady-window 0.2 --instants 11 --species-map 1=bulk",
                    dir / "log"),
            0)
      << read_text(dir / "log");
  EXPECT_NE(read_text(dir / "log").find("that frame is dropped"), std::string::npos)
      << read_text(dir / "log");
  const auto s = summary(out);
  EXPECT_EQ(at(s, {"frames_total"}), 60);
  EXPECT_EQ(at(s, {"instants"}), 11);
  EXPECT_NEAR(at(s, {"window", "from_time"}), 0.1, 1e-12);  // step 10000 * dt 1e-5
  EXPECT_NEAR(at(s, {"first_instant_time"}), 0.1, 1e-12);
  EXPECT_NEAR(at(s, {"last_instant_time"}), 0.59, 1e-12);
  // 2 * 48 in-layer (periodic) + 2 * 16 between the three layers.
  EXPECT_EQ(at(s, {"contacts", "n_pp", "mean"}), 128);
  EXPECT_EQ(at(s, {"contacts", "n_pp", "std_error"}), 0);
  EXPECT_EQ(at(s, {"coordination_mean", "bulk", "bulk", "mean"}), 2.0 * 128 / 48);
  // Q = sum V v_x / L_x for v_x = 1 in the steady window.
  const double q = 48 * 4.0 / 3 * kPi * std::pow(0.5005, 3) / 4;
  EXPECT_NEAR(at(s, {"flow", "flow_rate_bulk", "mean"}), q, 1e-12 * q);
  EXPECT_NEAR(at(s, {"flow", "mean_velocity_bulk", "mean"}), 1.0, 1e-12);
  EXPECT_NEAR(at(s, {"window", "travel_d_p"}), 0.59 - 0.1, 1e-12);
  // Kinetic energy, masses from density 6/pi: 48 * 0.5 * m * 1.
  EXPECT_NEAR(at(s, {"kinetic_energy", "translational", "mean"}), 24 * std::pow(0.5005 / 0.5, 3), 1e-9);

  // Against itself as reference: Q / Q0 = 1.
  const auto again = dir / "again";
  ASSERT_EQ(
      analyze(shell_word(dump) + " --out " + shell_word(again) + " --all --reference " + shell_word(out),
              dir / "log2"),
      0)
      << read_text(dir / "log2");
  const auto r = summary(again);
  // --all also averages the 10 fast frames: Q = q (10 * 2 + 50 * 1) / 60.
  EXPECT_NEAR(at(r, {"flow", "flow_rate_bulk", "mean"}), q * 70 / 60, 1e-12 * q);
  EXPECT_NEAR(at(r, {"flow_rate_ratio", "mean"}), 70.0 / 60, 1e-12);
  // Every bulk particle moves alike, so the paper's width x thickness reading scales the same.
  EXPECT_GT(at(r, {"flow", "flow_rate_layer", "mean"}), 0);
  EXPECT_NEAR(at(r, {"flow_rate_layer_ratio", "mean"}), 70.0 / 60, 1e-12);

  // --from 0 --to 0.195: frames 0-19, ten fast and ten slow.
  const auto part = dir / "part";
  ASSERT_EQ(analyze(shell_word(dump) + " --out " + shell_word(part) + " --from 0 --to 0.195", dir / "log3"),
            0)
      << read_text(dir / "log3");
  const auto p = summary(part);
  EXPECT_EQ(at(p, {"window", "frames_in_window"}), 20);
  EXPECT_NEAR(at(p, {"window", "to_time"}), 0.19, 1e-12);
  EXPECT_NEAR(at(p, {"flow", "mean_velocity_bulk", "mean"}), 1.5, 1e-12);
  EXPECT_EQ(analyze(shell_word(dump) + " --out " + shell_word(dir / "empty") + " --from 0.3 --to 0.2",
                    dir / "log4"),
            1);
  EXPECT_NE(read_text(dir / "log4").find("--to before the start"), std::string::npos) << read_text(dir / "log4");
}

// One frame of the 4 x 4 x 3 lattice of bulk spheres (radius 0.5005, pitch 1, at rest).
io::Frame lattice_frame() {
  io::Frame f;
  f.box.lo = {0, 0, 0};
  f.box.hi = {4, 4, 3};
  f.box.periodic = {true, true, false};
  f.has_angular_velocity = false;
  auto& p = f.particles;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int l = 0; l < 3; ++l) {
        const std::size_t k = p.size();
        p.resize(k + 1);
        p.id[k] = static_cast<std::int64_t>(k);
        p.species[k] = io::kBulk;
        p.radius[k] = 0.5005;
        p.mass[k] = 1.0;
        p.x[k] = i + 0.5;
        p.y[k] = j + 0.5;
        p.z[k] = l + 0.5;
      }
  return f;
}

TEST(AnalyzeCommand, H5mdTrajectoryUsesItsRecordedSteadyStateTime) {
  const auto dir = scratch("h5md");
  io::Frame f = lattice_frame();
  auto& p = f.particles;
  for (auto& v : p.vx) v = 0.5;
  const auto path = dir / "run.h5";
  {
    io::H5mdWriter writer(path.string(), io::Scene{}, f, {});
    for (int k = 0; k < 30; ++k) {
      f.step = 1000 * k;
      f.time = 0.01 * k;
      writer.append(f);
    }
    writer.set_steady_state_time(0.25);
    writer.close();
  }
  const auto out = dir / "out";
  ASSERT_EQ(analyze(shell_word(path) + " --out " + shell_word(out), dir / "log"), 0)
      << read_text(dir / "log");
  const auto s = summary(out);
  EXPECT_EQ(s.find("format")->as_string(), "h5md");
  EXPECT_EQ(s.find("window")->find("source")->as_string(), "recorded steady-state time");
  EXPECT_NEAR(at(s, {"window", "from_time"}), 0.25, 1e-12);
  EXPECT_EQ(at(s, {"instants"}), 5);
  EXPECT_EQ(at(s, {"contacts", "n_pp", "mean"}), 128);
  const double q = 48 * 4.0 / 3 * kPi * std::pow(0.5005, 3) * 0.5 / 4;
  EXPECT_NEAR(at(s, {"flow", "flow_rate_bulk", "mean"}), q, 1e-12 * q);
}

// Lubricant that fell out of the chute (below the bed) is in no count: two
// overlapping ones under the bed make no n_ll and no free lubricant.
TEST(AnalyzeCommand, ParticlesBelowTheBedAreCountedAsFallenOnly) {
  const auto dir = scratch("fallen");
  io::Frame f = lattice_frame();
  auto& p = f.particles;
  const auto add = [&p](int species, double r, double x, double y, double z) {
    const std::size_t k = p.size();
    p.resize(k + 1);
    p.id[k] = static_cast<std::int64_t>(k);
    p.species[k] = species;
    p.radius[k] = r;
    p.mass[k] = 1.0;
    p.x[k] = x;
    p.y[k] = y;
    p.z[k] = z;
  };
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) add(io::kBed, 0.5, i + 0.5, j + 0.5, -0.5);
  add(io::kLubricant, 0.05, 1.0, 1.0, -2.0);
  add(io::kLubricant, 0.05, 1.05, 1.0, -2.0);
  f.box.lo[2] = -3.0;
  const auto path = dir / "run.h5";
  {
    io::H5mdWriter writer(path.string(), io::Scene{}, f, {});
    for (int k = 0; k < 5; ++k) {
      f.step = 1000 * k;
      f.time = 0.01 * k;
      writer.append(f);
    }
    writer.close();
  }
  const auto out = dir / "out";
  ASSERT_EQ(analyze(shell_word(path) + " --all --out " + shell_word(out), dir / "log"), 0)
      << read_text(dir / "log");
  const auto s = summary(out);
  EXPECT_EQ(at(s, {"fallen", "mean"}), 2);
  EXPECT_EQ(at(s, {"contacts", "n_ll", "mean"}), 0);
  EXPECT_EQ(at(s, {"coverage", "free_lubricant", "mean"}), 0);
  EXPECT_EQ(at(s, {"contacts", "n_pp", "mean"}), 128);
}

// A flow that speeds up over the window is not stationary: its halves differ
// by many standard errors; the constant contact count gives z = 0.
TEST(AnalyzeCommand, StationarityComparesTheWindowsHalves) {
  const auto dir = scratch("stationarity");
  io::Frame f = lattice_frame();
  auto& p = f.particles;
  const auto write = [&](const fs::path& path, double ramp) {
    io::H5mdWriter writer(path.string(), io::Scene{}, f, {});
    for (int k = 0; k < 64; ++k) {
      f.step = 1000 * k;
      f.time = 0.01 * k;
      for (auto& v : p.vx) v = 0.5 + ramp * k;
      writer.append(f);
    }
    writer.close();
  };
  write(dir / "ramp.h5", 0.01);
  write(dir / "steady.h5", 0.0);
  ASSERT_EQ(analyze(shell_word(dir / "ramp.h5") + " --all --out " + shell_word(dir / "ramp"), dir / "log"), 0)
      << read_text(dir / "log");
  ASSERT_EQ(
      analyze(shell_word(dir / "steady.h5") + " --all --out " + shell_word(dir / "steady"), dir / "log"), 0)
      << read_text(dir / "log");
  const auto ramp = summary(dir / "ramp"), steady = summary(dir / "steady");
  // Halves of v_x = 0.5 + 0.01 k: means 0.655 and 0.975 (k = 0..31, 32..63).
  const double q_per_v = 48 * 4.0 / 3 * kPi * std::pow(0.5005, 3) / 4;
  EXPECT_NEAR(at(ramp, {"stationarity", "flow_rate_bulk", "first_half", "mean"}), 0.655 * q_per_v, 1e-9);
  EXPECT_NEAR(at(ramp, {"stationarity", "flow_rate_bulk", "second_half", "mean"}), 0.975 * q_per_v, 1e-9);
  EXPECT_GT(at(ramp, {"stationarity", "flow_rate_bulk", "z"}), 3);
  EXPECT_EQ(at(ramp, {"stationarity", "n_pp", "z"}), 0);
  EXPECT_EQ(at(steady, {"stationarity", "flow_rate_bulk", "z"}), 0);
  // MSER-5 over 64 instants (12 batches): a ramp never settles (cut at the
  // half-way limit, instant 30 = t 0.30); a constant is not cut. The latest
  // start over the quantities is the ramp's.
  EXPECT_TRUE(ramp.find("stationarity")->find("flow_rate_bulk")->find("mser_at_limit")->as_bool());
  EXPECT_NEAR(at(ramp, {"stationarity", "flow_rate_bulk", "mser_start_time"}), 0.30, 1e-12);
  EXPECT_NEAR(at(ramp, {"stationarity", "suggested_from"}), 0.30, 1e-12);
  EXPECT_EQ(at(steady, {"stationarity", "flow_rate_bulk", "mser_start_time"}), 0.0);
  EXPECT_FALSE(steady.find("stationarity")->find("flow_rate_bulk")->find("mser_at_limit")->as_bool());
  // The ramp's bulk accelerates at dv/dt = 0.01 / 0.01 tau = 1 d_p/tau^2, exactly
  // (no scatter: zero error); the steady lattice not at all. Either is a plug
  // (every layer at one speed): the bottom layer slips at the surface velocity.
  EXPECT_NEAR(at(ramp, {"flow", "acceleration_bulk", "slope"}), 1.0, 1e-9);
  EXPECT_LT(at(ramp, {"flow", "acceleration_bulk", "std_error"}), 1e-9);
  EXPECT_EQ(at(steady, {"flow", "acceleration_bulk", "slope"}), 0.0);
  EXPECT_EQ(at(steady, {"flow", "acceleration_bulk", "z"}), 0.0);
  EXPECT_NEAR(at(steady, {"flow", "slip_velocity", "mean"}), 0.5, 1e-12);
  EXPECT_NEAR(at(steady, {"flow", "slip_fraction"}), 1.0, 1e-12);
  // Segregation: the lattice's layers at z = 0.5, 1.5, 2.5; no lubricant.
  EXPECT_NEAR(at(steady, {"segregation", "height_bulk", "mean"}), 1.5, 1e-12);
  EXPECT_EQ(steady.find("segregation")->find("height_lubricant"), nullptr);
}

int powderflow_run(const std::string& args, const fs::path& log) {
  return apps_test::powderflow("run " + args + " --quiet", log);
}

// A run carried in segment files (powderflow run --restart A -o B, with a
// checkpoint-only file between two of them) analyses as the uninterrupted run:
// the same summary, given the files in any order.
TEST(AnalyzeCommand, SegmentsOfARunAnalyseAsTheWholeRun) {
  const auto dir = scratch("segments");
  const std::string demo = shell_word(std::string(POWDERFLOW_SOURCE_DIR) + "/examples/demo.ini");
  const std::string common = " --set fill.settle_time=0.001 --set run.output_interval=0.0005";
  const auto whole = dir / "whole.h5", part = dir / "part.h5", seg1 = dir / "seg1.h5", seg2 = dir / "seg2.h5";
  const auto log = dir / "log";
  ASSERT_EQ(powderflow_run(demo + " -o " + shell_word(whole) + common + " --set run.duration=0.004", log), 0)
      << read_text(log);
  ASSERT_EQ(powderflow_run(demo + " -o " + shell_word(part) + common + " --set run.duration=0.002", log), 0)
      << read_text(log);
  ASSERT_EQ(
      powderflow_run(
          "--restart " + shell_word(part) + " -o " + shell_word(seg1) + " --set run.duration=0.003", log),
      0)
      << read_text(log);
  // seg2 continues from a checkpoint-only copy of seg1's end (the way a run moves between machines).
  const auto carry = dir / "carry.h5";
  ASSERT_EQ(powderflow_run(
                "--restart " + shell_word(seg1) + " -o " + shell_word(carry) + " --checkpoint-only", log),
            0)
      << read_text(log);
  ASSERT_EQ(
      powderflow_run(
          "--restart " + shell_word(carry) + " -o " + shell_word(seg2) + " --set run.duration=0.004", log),
      0)
      << read_text(log);

  ASSERT_EQ(analyze(shell_word(whole) + " --all --out " + shell_word(dir / "a_whole"), log), 0)
      << read_text(log);
  ASSERT_EQ(analyze(shell_word(seg2) + " " + shell_word(part) + " " + shell_word(carry) + " " +
                        shell_word(seg1) + " --all --out " + shell_word(dir / "a_segments"),
                    log),
            0)
      << read_text(log);
  io::Json a = summary(dir / "a_whole"), b = summary(dir / "a_segments");
  EXPECT_EQ(at(a, {"frames_total"}), 9);
  a["inputs"] = io::Json();
  b["inputs"] = io::Json();
  EXPECT_EQ(a.dump(), b.dump());
  EXPECT_EQ(read_text(dir / "a_whole" / "flow_series.csv"), read_text(dir / "a_segments" / "flow_series.csv"));

  // A missing middle segment is a gap, named; so is a file of another run.
  EXPECT_EQ(
      analyze(shell_word(part) + " " + shell_word(seg2) + " --all --out " + shell_word(dir / "gap"), log), 1);
  EXPECT_NE(read_text(log).find(seg2.string() + ": starts at step"), std::string::npos) << read_text(log);
  EXPECT_NE(read_text(log).find("after a gap"), std::string::npos) << read_text(log);
  const auto other = dir / "other.h5";
  ASSERT_EQ(
      powderflow_run(
          demo + " -o " + shell_word(other) + common + " --set run.duration=0.001 --set bulk.count=20", log),
      0)
      << read_text(log);
  EXPECT_EQ(
      analyze(shell_word(part) + " " + shell_word(other) + " --all --out " + shell_word(dir / "other"), log),
      1);
  EXPECT_NE(read_text(log).find("not a segment of the same run"), std::string::npos) << read_text(log);
  EXPECT_FALSE(fs::exists(dir / "gap" / "summary.json"));
}

TEST(AnalyzeCommand, RealLiggghtsDumpAndErrors) {
  const auto dir = scratch("errors");
  const std::string data =
      shell_word(std::string(POWDERFLOW_SOURCE_DIR) + "/tests/data/liggghts/dump.tiny.gz");
  ASSERT_EQ(analyze(data + " --out " + shell_word(dir / "tiny") + " --all --dt 1e-4 --contacts", dir / "log"),
            0)
      << read_text(dir / "log");
  const auto s = summary(dir / "tiny");
  EXPECT_EQ(at(s, {"frames_total"}), 4);
  EXPECT_TRUE(fs::exists(dir / "tiny" / "contacts" / "contacts_300.csv"));
  // Steady state cannot be found in 0.03 tau with a 5 tau window: a clear error.
  EXPECT_EQ(analyze(data + " --out " + shell_word(dir / "none") + " --dt 1e-4", dir / "log2"), 1);
  EXPECT_NE(read_text(dir / "log2").find("no steady state"), std::string::npos) << read_text(dir / "log2");
  EXPECT_EQ(analyze("/nonexistent.dump --out " + shell_word(dir / "x"), dir / "log3"), 1);
  EXPECT_NE(read_text(dir / "log3").find("/nonexistent.dump"), std::string::npos) << read_text(dir / "log3");
}

}  // namespace
}  // namespace powderflow
