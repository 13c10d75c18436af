// The exported deck runs in real LIGGGHTS and reproduces the scene's physics:
// a head-on collision of two equal spheres rebounds with the pair's
// restitution (LIGGGHTS's hertz model makes e independent of impact speed).
#include "io/liggghts_deck.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "io/liggghts_dump.h"
#include "io/shell_word.h"

namespace io = powderflow::io;
namespace fs = std::filesystem;

namespace {

io::Scene collision_scene(double restitution_ll) {
  return io::read_scene(std::string(POWDERFLOW_SOURCE_DIR) + "/examples/seed_nr0.ini",
                        {"box.gravity=0", "restitution.lubricant-lubricant=" + std::to_string(restitution_ll),
                         "run.time_step=2e-6"});
}

// Two equal spheres of species s approaching along x with relative speed v,
// and a bulk sphere at rest far away (LIGGGHTS requires type 1 to be present).
io::Frame head_on(int species, double radius, double mass, double v) {
  io::Frame f;
  f.box.lo = {0, 0, -1};
  f.box.hi = {5, 5, 10};
  f.particles.resize(3);
  auto& p = f.particles;
  p.id[2] = 2;
  p.species[2] = io::kBulk;
  p.radius[2] = 0.5;
  p.mass[2] = 1;
  p.x[2] = p.y[2] = 0.5;
  p.z[2] = 0.5;
  p.vx[2] = p.vy[2] = p.vz[2] = p.wx[2] = p.wy[2] = p.wz[2] = 0;
  for (int i = 0; i < 2; ++i) {
    p.id[i] = i;  // LIGGGHTS atom IDs 1 and 2
    p.species[i] = species;
    p.radius[i] = radius;
    p.mass[i] = mass;
    p.y[i] = 2.5;
    p.z[i] = 5;
    p.vy[i] = p.vz[i] = p.wx[i] = p.wy[i] = p.wz[i] = 0;
  }
  p.x[0] = 2.5 - radius - 0.1 * radius;
  p.x[1] = 2.5 + radius + 0.1 * radius;
  p.vx[0] = v / 2;
  p.vx[1] = -v / 2;
  return f;
}

bool have_liggghts() { return std::system("command -v liggghts >/dev/null 2>&1") == 0; }

// Last frame's values of column `column` (0 = id) for atoms 1 and 2 of a dump
// custom file of the deck's layout (id type x y z vx vy vz omegax omegay omegaz radius).
std::pair<double, double> final_column(const fs::path& dump, int column) {
  std::ifstream in(dump);
  std::string line, last_atoms_block;
  std::vector<std::string> block;
  double v1 = NAN, v2 = NAN;
  bool in_atoms = false;
  while (std::getline(in, line)) {
    if (line.rfind("ITEM:", 0) == 0) {
      in_atoms = line.rfind("ITEM: ATOMS", 0) == 0;
      continue;
    }
    if (!in_atoms) continue;
    std::istringstream row(line);
    std::vector<double> values;
    for (double v; row >> v;) values.push_back(v);
    if (values.size() <= static_cast<std::size_t>(column)) continue;
    if (values[0] == 1) v1 = values[column];
    if (values[0] == 2) v2 = values[column];
  }
  return {v1, v2};
}

struct Case {
  int species;
  double restitution;
  double relative_tolerance;
};

class LiggghtsDeck : public ::testing::TestWithParam<Case> {};

// Three bulk spheres at rest at z = 5 (ids 0-2), a 5 x 5 bed at z = 0 (ids 3-27),
// a lubricant sphere shot down through the bed's hole at (1, 1) at vz = -20
// (id 28) and one below the floor already (id 29). Gravity along -z.
io::Frame bed_and_falling_lubricant() {
  io::Frame f = head_on(io::kBulk, 0.5, 1, 0);  // ids 0, 1 apart at z = 5; id 2 at rest
  auto& p = f.particles;
  const auto add = [&p](int species, double r, double x, double y, double z, double vz) {
    const std::size_t k = p.size();
    p.resize(k + 1);
    p.id[k] = static_cast<std::int64_t>(k);
    p.species[k] = species;
    p.radius[k] = r;
    p.mass[k] = species == io::kLubricant ? 1e-3 / 2.4 : 1.0;
    p.x[k] = x;
    p.y[k] = y;
    p.z[k] = z;
    p.vx[k] = p.vy[k] = p.wx[k] = p.wy[k] = p.wz[k] = 0;
    p.vz[k] = vz;
  };
  p.z[2] = 5;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) add(io::kBed, 0.5, i + 0.5, j + 0.5, 0.0, 0.0);
  add(io::kLubricant, 0.05, 1.0, 1.0, 0.0, -20.0);  // reaches the floor (z = -1.5) at ~0.0748 tau
  add(io::kLubricant, 0.05, 2.0, 2.0, -3.0, 0.0);   // below the floor already
  return f;
}

std::vector<long> atom_counts(const fs::path& dump) {
  std::ifstream in(dump);
  std::vector<long> counts;
  for (std::string line; std::getline(in, line);) {
    if (line == "ITEM: NUMBER OF ATOMS" && std::getline(in, line)) counts.push_back(std::stol(line));
  }
  return counts;
}

TEST(LiggghtsDeckText, MapsTheMaterialTable) {
  const io::Scene scene = io::read_scene(std::string(POWDERFLOW_SOURCE_DIR) + "/examples/seed_nr100.ini");
  const std::string deck = io::liggghts_input_text(scene, head_on(io::kBulk, 0.5, 1, 1), {});
  // Row-major 3x3 symmetric matrices in type order bulk, lubricant, bed.
  EXPECT_NE(deck.find("coefficientFriction peratomtypepair 3 0.3 0.1 0.2 0.1 0.01 0.1 0.2 0.1 0.2"), std::string::npos);
  EXPECT_NE(deck.find("coefficientRestitution peratomtypepair 3 0.7 0.3 0.7 0.3 0.051 0.3 0.7 0.3 0.7"),
            std::string::npos);
  EXPECT_NE(deck.find("cohesionEnergyDensity peratomtypepair 3 0 80000 0 80000 0 80000 0 80000 0"), std::string::npos);
  char timestep[64];
  std::snprintf(timestep, sizeof timestep, "timestep %g", scene.time_step);  // the scene's step, 4e-05
  EXPECT_NE(deck.find(timestep), std::string::npos) << timestep;
  EXPECT_NE(deck.find("boundary p p m"), std::string::npos);
}

TEST(LiggghtsDeckText, RefusesWhatLiggghtsCannotExpress) {
  const io::Scene scene = io::read_scene(std::string(POWDERFLOW_SOURCE_DIR) + "/examples/seed_nr0.ini",
                                         {"contact.tangential_model=lammps"});
  EXPECT_THROW(io::liggghts_input_text(scene, head_on(io::kBulk, 0.5, 1, 1), {}), std::runtime_error);

  // Recycling what falls through the bed makes z periodic: refused, naming the key, when the
  // floor lies closer below the bed than the largest mobile radius (head_on's 0.5).
  const std::string seed = std::string(POWDERFLOW_SOURCE_DIR) + "/examples/seed_nr0.ini";
  try {
    io::liggghts_input_text(
        io::read_scene(seed, {"bed.drain=recycle", "bed.backing_wall=false", "bed.drain_depth=0.4"}),
        bed_and_falling_lubricant(), {});
    ADD_FAILURE() << "a recycling deck whose floor lies 0.4 below the bed was exported";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bed.drain_depth (0.4 d_p)"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(io::liggghts_input_text(
      io::read_scene(seed, {"bed.drain=recycle", "bed.backing_wall=false", "bed.drain_depth=0.5"}),
      bed_and_falling_lubricant(), {}));
  // The re-entry slab must clear the frame: a box barely taller than the frame is refused.
  io::LiggghtsDeckOptions low;
  low.recycle_height_factor = 1.2;
  EXPECT_THROW(io::liggghts_input_text(io::read_scene(seed, {"bed.drain=recycle", "bed.backing_wall=false"}),
                                       bed_and_falling_lubricant(), low),
               std::runtime_error);
  // With the backing wall nothing falls out: the setting changes nothing in the deck.
  EXPECT_EQ(
      io::liggghts_input_text(io::read_scene(seed, {"bed.drain=recycle"}), head_on(io::kBulk, 0.5, 1, 1), {}),
      io::liggghts_input_text(io::read_scene(seed), head_on(io::kBulk, 0.5, 1, 1), {}));
}

TEST(LiggghtsDeckFiles, NeverOverwritesWithoutForce) {
  const fs::path dir = fs::temp_directory_path() / ("pf_deck_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const io::Scene scene = collision_scene(0.051);
  std::ofstream(dir / "in.scene") << "precious";
  EXPECT_THROW(io::write_liggghts_deck(scene, head_on(io::kBulk, 0.5, 1, 1), (dir / "in.scene").string(), {}, false),
               std::runtime_error);
  std::ifstream in(dir / "in.scene");
  std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(text, "precious");
  fs::remove_all(dir);
}

// Writes the deck of (scene, frame) into a fresh folder and runs it with
// `launcher liggghts`; returns the folder (the caller removes it), or an empty
// path after reporting the failure.
fs::path run_deck(const io::Scene& scene, const io::Frame& frame, const io::LiggghtsDeckOptions& opt,
                  const std::string& tag, const std::string& launcher) {
  const fs::path dir = fs::temp_directory_path() /
                       ("pf lg_" + std::to_string(::getpid()) + "_" + tag);  // a space: cd must quote it
  fs::create_directories(dir);
  io::write_liggghts_deck(scene, frame, (dir / "in.scene").string(), opt, true);
  const std::string cmd =
      "cd " + io::shell_word(dir) + " && " + launcher + " liggghts -in in.scene -log none > out.txt 2>&1";
  if (std::system(cmd.c_str()) != 0) {
    ADD_FAILURE() << "liggghts failed: " << cmd << "; see " << dir / "out.txt";
    return {};
  }
  return dir;
}

// Restitution measured by running the exported deck with `launcher liggghts`.
double liggghts_restitution(int species, double e, double v, const std::string& launcher) {
  const io::Scene scene = collision_scene(species == io::kLubricant ? e : 0.051);
  const double d = species == io::kBulk ? scene.bulk.diameter : scene.lubricant.diameter;
  const double density = species == io::kBulk ? scene.bulk.density : scene.lubricant.density;
  const double mass = density * M_PI / 6 * d * d * d;
  io::LiggghtsDeckOptions opt;
  // The gap closes at 0.2 r / v; the contact lasts < 0.01; run well past it.
  opt.run_steps = std::llround((0.2 * d / 2 / v + 0.05) / scene.time_step);
  opt.dump_every = opt.run_steps;
  const fs::path dir = run_deck(scene, head_on(species, d / 2, mass, v), opt,
                                std::to_string(species) + "_" + std::to_string(v), launcher);
  if (dir.empty()) return NAN;
  const auto [v1, v2] = final_column(dir / "dump.scene", 5);
  fs::remove_all(dir);
  const double e_measured = (v2 - v1) / v;
  std::cout << launcher << " LIGGGHTS e(species " << species << ", v " << v << ") = " << e_measured << " (target "
            << e << ")\n";
  return e_measured;
}

}  // namespace

TEST_P(LiggghtsDeck, HeadOnCollisionReboundsWithTheRestitution) {
  if (!have_liggghts()) GTEST_SKIP() << "liggghts not installed (apt-get install --no-install-recommends liggghts)";
  const auto [species, e, tolerance] = GetParam();
  for (double v : {0.05, 0.5}) {
    EXPECT_NEAR(liggghts_restitution(species, e, v, ""), e, tolerance * e) << "v = " << v;
  }
}

TEST(LiggghtsDeckMpi, TwoRanksGiveTheSameRebound) {
  if (!have_liggghts() || std::system("command -v mpirun >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "liggghts or mpirun not installed (apt-get install --no-install-recommends liggghts openmpi-bin)";
  }
  const double serial = liggghts_restitution(io::kBulk, 0.7, 0.5, "");
  const double two_ranks = liggghts_restitution(io::kBulk, 0.7, 0.5, "mpirun --allow-run-as-root --oversubscribe -np 2");
  EXPECT_NEAR(two_ranks, serial, 1e-9);
}

// Rolling friction maps to `rolling_friction cdt` with the same coefficients:
// two bulk spheres held by cohesion in zero gravity, spinning like meshed gears
// about z (no sliding at the contact), slow down at mu_r F_el R* / I in
// LIGGGHTS as in the analytical solution (tests/sim/engine_test.cpp has the
// same check of our engine). F_el = k_n delta at the elastic-cohesive balance.
TEST(LiggghtsDeckRolling, MeshedSpinningPairSlowsAtTheCdtRate) {
  if (!have_liggghts())
    GTEST_SKIP() << "liggghts not installed (apt-get install --no-install-recommends liggghts)";
  const double c = 1e5, mu_r = 0.05, r = 0.5, r_eff = 0.25, w0 = 2.0;
  const io::Scene scene = io::read_scene(std::string(POWDERFLOW_SOURCE_DIR) + "/examples/seed_nr0.ini",
                                         {"box.gravity=0", "cohesion.bulk-bulk=" + std::to_string(c),
                                          "rolling_friction.bulk-bulk=0.05", "run.time_step=1e-5"});
  const std::string deck = io::liggghts_input_text(scene, head_on(io::kBulk, r, 1, 0), {});
  EXPECT_NE(deck.find("coefficientRollingFriction peratomtypepair 3 0.05 0 0 0 0 0 0 0 0"),
            std::string::npos);
  EXPECT_NE(deck.find("cohesion sjkr rolling_friction cdt"), std::string::npos);

  const double y_eff = scene.youngs_modulus / (2 * (1 - scene.poisson_ratio * scene.poisson_ratio));
  const auto excess = [&](double delta) {  // elastic minus SJKR force of two spheres of radius r
    const double d = 2 * r - delta;
    const double area = M_PI / 4 * delta * (2 * r - delta) * (2 * r - delta) * (4 * r - delta) / (d * d);
    return (4.0 / 3.0) * y_eff * std::sqrt(r_eff) * std::pow(delta, 1.5) - c * area;
  };
  double lo = 1e-9, hi = 0.1;
  for (int k = 0; k < 200; ++k) (excess(0.5 * (lo + hi)) < 0 ? lo : hi) = 0.5 * (lo + hi);
  const double delta = 0.5 * (lo + hi);
  const double rate =
      mu_r * (4.0 / 3.0) * y_eff * std::sqrt(r_eff) * std::pow(delta, 1.5) * r_eff / (0.4 * r * r);

  io::Frame f = head_on(io::kBulk, r, 1, 0);
  f.particles.x[0] = 2.5 - 0.5 * (2 * r - delta);
  f.particles.x[1] = 2.5 + 0.5 * (2 * r - delta);
  f.particles.wz[0] = w0;
  f.particles.wz[1] = -w0;
  io::LiggghtsDeckOptions opt;
  opt.run_steps = std::llround(0.5 * w0 / rate / scene.time_step);  // half way to a stop
  opt.dump_every = opt.run_steps;
  const fs::path dir = run_deck(scene, f, opt, "rolling", "");
  if (dir.empty()) return;
  const auto [w1, w2] = final_column(dir / "dump.scene", 10);
  fs::remove_all(dir);
  const double expected = w0 - rate * static_cast<double>(opt.run_steps) * scene.time_step;
  EXPECT_NEAR(w1, expected, 1e-3 * w0);
  EXPECT_NEAR(w2, -expected, 1e-3 * w0);
}

// Without the backing wall the deck's floor is fixed at the bed's bottom
// minus bed.drain_depth (boundary p p fm): a lubricant sphere shot down
// through a hole of the bed is lost there, as our engine drains it, and one
// already below the floor (drained before the frame) is not exported.
TEST(LiggghtsDeckDrain, WhatFallsOutOfTheChuteIsLostAtTheFloor) {
  if (!have_liggghts())
    GTEST_SKIP() << "liggghts not installed (apt-get install --no-install-recommends liggghts)";
  const io::Scene scene =
      io::read_scene(std::string(POWDERFLOW_SOURCE_DIR) + "/examples/seed_nr0.ini",
                     {"bed.backing_wall=false", "box.inclination=0", "run.time_step=1e-5"});
  const io::Frame f = bed_and_falling_lubricant();
  const std::size_t n = f.particles.size();

  ASSERT_EQ(io::liggghts_drain_floor(scene, f), -1.5);
  EXPECT_FALSE(io::liggghts_drain_floor(
      io::read_scene(std::string(POWDERFLOW_SOURCE_DIR) + "/examples/seed_nr0.ini"), f))
      << "the backing wall keeps everything in: no floor";
  EXPECT_NE(io::liggghts_input_text(scene, f, {}).find("boundary p p fm"), std::string::npos);
  const std::string data = io::liggghts_data_text(f, io::liggghts_drain_floor(scene, f));
  EXPECT_NE(data.find(std::to_string(n - 1) + " atoms"), std::string::npos);
  EXPECT_NE(data.find("-1.5 "), std::string::npos) << "the box starts at the floor";

  io::LiggghtsDeckOptions opt;
  opt.run_steps = 10000;  // 0.1 tau
  opt.dump_every = 5000;
  const fs::path dir = run_deck(scene, f, opt, "drain", "");
  if (dir.empty()) return;
  const std::vector<long> counts = atom_counts(dir / "dump.scene");
  ASSERT_EQ(counts.size(), 3u) << "frames at steps 0, 5000, 10000";
  EXPECT_EQ(counts[0], static_cast<long>(n - 1));
  EXPECT_EQ(counts[1], static_cast<long>(n - 1)) << "at 0.05 tau it is still above the floor (z = -1.0)";
  EXPECT_EQ(counts[2], static_cast<long>(n - 2)) << "lost at the floor";
  fs::remove_all(dir);
}

// bed.drain = recycle: z is periodic, so the lubricant sphere shot through the
// floor comes back at the top, in the re-entry slab, and at the next re-entry
// step (every 1000 steps here) is set down at rest above the highest centre:
// from then on it falls freely from rest (v = -g (t - t_r), exact in velocity
// Verlet under a constant force), nothing is ever lost, the bulk spheres fall
// untouched, and two ranks give the same trajectory.
TEST(LiggghtsDeckDrain, WhatFallsOutReentersAtRestAboveTheFlow) {
  const io::Scene scene = io::read_scene(
      std::string(POWDERFLOW_SOURCE_DIR) + "/examples/seed_nr0.ini",
      {"bed.backing_wall=false", "bed.drain=recycle", "box.inclination=0", "run.time_step=1e-5"});
  io::Frame f = bed_and_falling_lubricant();
  {  // and a lubricant sphere in flight high above (id 30), falling from rest
    auto& p = f.particles;
    const std::size_t k = p.size();
    p.resize(k + 1);
    p.id[k] = 30;
    p.species[k] = io::kLubricant;
    p.radius[k] = 0.05;
    p.mass[k] = 1e-3 / 2.4;
    p.x[k] = p.y[k] = 4.0;
    p.z[k] = 10.0;
    p.vx[k] = p.vy[k] = p.vz[k] = p.wx[k] = p.wy[k] = p.wz[k] = 0;
  }
  const std::int64_t shot = 28 + io::kLiggghtsIdOffset, flyer = 30 + io::kLiggghtsIdOffset;
  const std::size_t n = f.particles.size();
  io::LiggghtsDeckOptions opt;
  opt.run_steps = 20500;  // not a multiple of the re-entry interval: a last short run
  opt.dump_every = 1000;
  opt.recycle_every = 1000;
  const auto box = io::liggghts_recycle_box(scene, f, opt);
  ASSERT_TRUE(box);
  EXPECT_EQ(box->floor, -1.5);
  EXPECT_DOUBLE_EQ(box->ceiling, -1.5 + 3 * (10.05 + 1.5))
      << "three times the frame's height above the floor";
  EXPECT_DOUBLE_EQ(box->slab_bottom, box->ceiling - 2.0) << "two of the largest diameters";
  EXPECT_EQ(io::liggghts_recycle_box(scene, f, {})->every, 5000) << "0.05 tau by default";
  const std::string deck = io::liggghts_input_text(scene, f, opt);
  EXPECT_NE(deck.find("boundary p p p\n"), std::string::npos);
  EXPECT_NE(deck.find("run 20000 pre no post no every 1000 \"set region reentry"), std::string::npos) << deck;
  EXPECT_NE(deck.find("\nrun 500 post no\n"), std::string::npos) << deck;
  {
    std::istringstream data(io::liggghts_data_text(f, box->floor, box->ceiling));
    std::string line;
    while (std::getline(data, line) && line.find("zlo zhi") == std::string::npos) {
    }
    std::istringstream bounds(line);
    double lo = 0, hi = 0;
    bounds >> lo >> hi;
    EXPECT_EQ(lo, -1.5) << line;
    EXPECT_EQ(hi, box->ceiling) << line;
  }

  if (!have_liggghts())
    GTEST_SKIP() << "liggghts not installed (apt-get install --no-install-recommends liggghts)";
  const bool have_mpirun = std::system("command -v mpirun >/dev/null 2>&1") == 0;
  std::vector<io::Frame> last_frames;
  for (const std::string& launcher :
       {std::string(), std::string("mpirun --allow-run-as-root --oversubscribe -np 2")}) {
    if (!launcher.empty() && !have_mpirun) continue;
    SCOPED_TRACE(launcher.empty() ? "serial" : launcher);
    const fs::path dir = run_deck(scene, f, opt, launcher.empty() ? "recycle" : "recycle_mpi", launcher);
    if (dir.empty()) return;
    EXPECT_EQ(atom_counts(dir / "dump.scene"), std::vector<long>(21, static_cast<long>(n - 1)))
        << "frames at steps 0, 1000, ..., 20000, none lost";
    io::LiggghtsDumpOptions read;
    read.time_step = scene.time_step;
    read.species_of_type = io::parse_species_map("1=bulk,2=lubricant,3=bed");
    const auto frames = io::read_liggghts_dump((dir / "dump.scene").string(), read);
    ASSERT_EQ(frames.size(), 21u);
    const double t_r = 0.08;  // first re-entry step after the crossing at ~0.0748 tau
    double z_r = NAN;
    for (const io::Frame& fr : frames) {
      const auto& p = fr.particles;
      const double t = fr.time;
      for (std::size_t i = 0; i < p.size(); ++i) {
        if (p.species[i] == io::kBulk) {  // free fall from rest, touching nothing
          EXPECT_NEAR(p.vz[i], -t, 1e-9) << "bulk at t = " << t;
          EXPECT_NEAR(p.z[i], 5 - t * t / 2, 1e-9) << "bulk at t = " << t;
        }
        if (p.id[i] == flyer) {  // never counts as the flow's top, and never re-enters
          EXPECT_NEAR(p.z[i], 10 - t * t / 2, 1e-9) << "the flyer at t = " << t;
          continue;
        }
        if (p.id[i] != shot) continue;
        if (t < 0.074) {
          EXPECT_NEAR(p.z[i], -20 * t - t * t / 2, 1e-9) << "falling through the hole at t = " << t;
        } else if (t < t_r + 1e-9) {
          EXPECT_GT(p.z[i], box->slab_bottom) << "come back in the re-entry slab at t = " << t;
          EXPECT_NEAR(p.vz[i], -20 - t, 1e-9);
        } else {
          EXPECT_NEAR(p.vz[i], -(t - t_r), 1e-9) << "from rest at the re-entry, t = " << t;
          EXPECT_EQ(p.vx[i], 0);
          EXPECT_EQ(p.vy[i], 0);
          EXPECT_EQ(p.wx[i], 0);
          EXPECT_EQ(p.wy[i], 0);
          EXPECT_EQ(p.wz[i], 0);
          const double z0 = p.z[i] + (t - t_r) * (t - t_r) / 2;  // where it was set down
          if (std::isnan(z_r)) z_r = z0;
          EXPECT_NEAR(z0, z_r, 1e-9) << "one re-entry, then free fall: t = " << t;
          EXPECT_GE(p.x[i], 0);
          EXPECT_LT(p.x[i], 5);
          EXPECT_GE(p.y[i], 0);
          EXPECT_LT(p.y[i], 5);
        }
      }
    }
    // Above the highest centre at the re-entry of a bulk sphere (5 - t_r^2 / 2; the lubricant
    // sphere in flight, at ~10, does not count) plus the largest radius (0.5), by 2-4 of its
    // own radii (0.05).
    const double flow_top = 5 - t_r * t_r / 2 + 0.5;
    EXPECT_GE(z_r, flow_top + 0.1 - 1e-9);
    EXPECT_LE(z_r, flow_top + 0.2 + 1e-9);
    last_frames.push_back(frames.back());
    fs::remove_all(dir);
  }
  if (last_frames.size() == 2) {
    const auto &a = last_frames[0].particles, &b = last_frames[1].particles;
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a.id[i], b.id[i]);
      EXPECT_NEAR(a.z[i], b.z[i], 1e-12) << "two ranks, id " << a.id[i];
      EXPECT_NEAR(a.x[i], b.x[i], 1e-12) << "two ranks, id " << a.id[i];
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Pairs, LiggghtsDeck,
                         // LIGGGHTS's closed-form hertz damping itself misses e = 0.051 by ~1.6 %
                         // (docs/liggghts.md); the mapping is checked to 1 % where LIGGGHTS is exact.
                         ::testing::Values(Case{io::kBulk, 0.7, 0.01}, Case{io::kLubricant, 0.051, 0.03},
                                           Case{io::kLubricant, 0.3, 0.01}));
