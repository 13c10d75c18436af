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

// Last frame's x velocities of atoms 1 and 2 from a dump custom file.
std::pair<double, double> final_vx(const fs::path& dump) {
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
    long id, type;
    double x, y, z, vx;
    row >> id >> type >> x >> y >> z >> vx;
    if (id == 1) v1 = vx;
    if (id == 2) v2 = vx;
  }
  return {v1, v2};
}

struct Case {
  int species;
  double restitution;
  double relative_tolerance;
};

class LiggghtsDeck : public ::testing::TestWithParam<Case> {};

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

// Restitution measured by running the exported deck with `launcher liggghts`.
double liggghts_restitution(int species, double e, double v, const std::string& launcher) {
  const io::Scene scene = collision_scene(species == io::kLubricant ? e : 0.051);
  const double d = species == io::kBulk ? scene.bulk.diameter : scene.lubricant.diameter;
  const double density = species == io::kBulk ? scene.bulk.density : scene.lubricant.density;
  const double mass = density * M_PI / 6 * d * d * d;
  const fs::path dir = fs::temp_directory_path() / ("pf_lg_" + std::to_string(::getpid()) + "_" +
                                                    std::to_string(species) + "_" + std::to_string(v));
  fs::create_directories(dir);
  io::LiggghtsDeckOptions opt;
  // The gap closes at 0.2 r / v; the contact lasts < 0.01; run well past it.
  opt.run_steps = std::llround((0.2 * d / 2 / v + 0.05) / scene.time_step);
  opt.dump_every = opt.run_steps;
  io::write_liggghts_deck(scene, head_on(species, d / 2, mass, v), (dir / "in.scene").string(), opt, true);
  const std::string cmd = "cd " + dir.string() + " && " + launcher + " liggghts -in in.scene -log none > out.txt 2>&1";
  if (std::system(cmd.c_str()) != 0) {
    ADD_FAILURE() << "liggghts failed: " << cmd << "; see " << dir / "out.txt";
    return NAN;
  }
  const auto [v1, v2] = final_vx(dir / "dump.scene");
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

INSTANTIATE_TEST_SUITE_P(Pairs, LiggghtsDeck,
                         // LIGGGHTS's closed-form hertz damping itself misses e = 0.051 by ~1.6 %
                         // (docs/liggghts.md); the mapping is checked to 1 % where LIGGGHTS is exact.
                         ::testing::Values(Case{io::kBulk, 0.7, 0.01}, Case{io::kLubricant, 0.051, 0.03},
                                           Case{io::kLubricant, 0.3, 0.01}));
