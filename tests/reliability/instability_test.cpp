// Instability: scenes that must blow up stop with the stability error naming
// the pair type and a suggested time step, within a timeout (never a hang),
// and never leave a non-finite number in the trajectory.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <regex>

#include "io/h5md_reader.h"
#include "io/scene.h"
#include "sim/timestep.h"
#include "tests/reliability/run_program.h"

namespace powderflow::reliability {
namespace {

// The engine's own estimate (sim::Engine uses the free-fall speed from the fill height).
double stable_dt() {
  const io::Scene scene = io::read_scene(demo_scene());
  return sim::estimate_timestep(scene, std::sqrt(2.0 * scene.gravity * scene.fill_height)).stable_dt;
}

std::vector<std::string> with_sets(const std::string& out, const std::vector<std::string>& sets) {
  std::vector<std::string> args{"run", demo_scene(), "-o", out, "--threads", "1", "--quiet",
                                "--set", "fill.settle_time=0.2", "--set", "run.duration=0.2"};
  for (const auto& s : sets) {
    args.push_back("--set");
    args.push_back(s);
  }
  return args;
}

void expect_all_finite(const std::vector<double>& v, const std::string& what) {
  for (std::size_t i = 0; i < v.size(); ++i) {
    ASSERT_TRUE(std::isfinite(v[i])) << what << "[" << i << "] = " << v[i];
  }
}

// Every value in the trajectory (frames, kinetic energy, checkpoint) is finite.
void expect_finite_trajectory(const std::string& path) {
  if (!std::filesystem::exists(path)) return;
  const io::H5mdReader reader(path);
  for (std::size_t k = 0; k < reader.num_frames(); ++k) {
    const io::Frame f = reader.read_frame(k);
    const auto& p = f.particles;
    for (const auto* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.radius, &p.mass}) {
      expect_all_finite(*v, "frame " + std::to_string(k));
    }
  }
  const io::TimeSeries ke = reader.kinetic_energy();
  expect_all_finite(ke.value, "kinetic energy");
  if (reader.has_checkpoint()) {
    const io::Checkpoint c = reader.read_checkpoint();
    const auto& p = c.frame.particles;
    for (const auto* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz}) {
      expect_all_finite(*v, "checkpoint");
    }
    expect_all_finite(c.history.sx, "checkpoint history");
  }
}

// Runs a scene that must fail; returns the suggested time step of the message.
double expect_stability_error(const std::vector<std::string>& sets) {
  ScratchDir dir("instability");
  const std::string out = dir.file("run.h5");
  ProgramOptions opt;
  opt.timeout = std::chrono::seconds(30);
  const ProgramResult r = run_program(with_sets(out, sets), opt);
  SCOPED_TRACE(command_text(with_sets(out, sets)));
  EXPECT_FALSE(r.timed_out) << "hang:\n" << r.output;
  EXPECT_EQ(r.signal, 0) << r.output;
  EXPECT_NE(r.exit_code, 0) << r.output;
  std::smatch pair, dt;
  EXPECT_TRUE(std::regex_search(r.output, pair, std::regex("pair type (bulk|lubricant|bed)-(bulk|lubricant|bed|wall)")))
      << "no pair type named:\n" << r.output;
  const bool has_dt = std::regex_search(r.output, dt, std::regex("suggested stable time step ([0-9.e+-]+) tau"));
  EXPECT_TRUE(has_dt) << "no suggested time step:\n" << r.output;
  EXPECT_EQ(r.output.find("nan"), std::string::npos) << r.output;
  expect_finite_trajectory(out);
  return has_dt ? std::stod(dt[1]) : NAN;
}

std::vector<std::string> every_pair(const std::string& table, const std::string& value) {
  std::vector<std::string> sets;
  for (const char* pair : {"bulk-bulk", "bulk-lubricant", "lubricant-lubricant", "bulk-bed", "lubricant-bed"}) {
    sets.push_back(table + "." + pair + "=" + value);
  }
  return sets;
}

TEST(Instability, TenTimesTheStableTimeStep) {
  const double dt = 10.0 * stable_dt();
  const double suggested = expect_stability_error({"run.time_step=" + std::to_string(dt)});
  EXPECT_LT(suggested, dt) << "the suggestion must be a smaller step";
}

TEST(Instability, NoDampingAndHugeOverlaps) {
  // Restitution 1 everywhere, and a step 25x the estimate: overlaps grow
  // past the radius within a few contacts.
  const double dt = 25.0 * stable_dt();
  auto sets = every_pair("restitution", "1");
  sets.push_back("run.time_step=" + std::to_string(dt));
  const double suggested = expect_stability_error(sets);
  EXPECT_LT(suggested, dt);
}

TEST(Instability, CohesionFarAboveTheHertzStiffness) {
  // Cohesion energy density 1e9 m_p g / d_p^2 against Y = 9.25e6: SJKR wins at
  // every overlap below the radius (sim::sjkr_equilibrium_overlap = inf).
  auto sets = every_pair("cohesion", "1e9");
  expect_stability_error(sets);
}

}  // namespace
}  // namespace powderflow::reliability
