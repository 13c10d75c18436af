// End-to-end: `powderflow export-liggghts --restart RUN.h5` continues a
// trajectory in LIGGGHTS from its last checkpoint: the deck's state is the
// checkpoint's to the last digit, its steps (and so the dumps' times) go on
// from it, the dumps come back with the masses, and the flow goes on as ours.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>

#include "io/h5md_reader.h"
#include "io/liggghts_dump.h"
#include "io/shell_word.h"
#include "tests/apps/shell_program.h"

namespace powderflow {
namespace {

namespace fs = std::filesystem;
using io::shell_word;

const std::string kScene = shell_word(std::string(POWDERFLOW_SOURCE_DIR) + "/examples/demo.ini");
// The demo as it is: 1.5 tau settling, 0.5 tau of flow at dt = 1e-5 (the bulk on the bed, its
// lubricant on it: ~350 contacts); a frame and a checkpoint every 0.05 tau.
const std::string kSettled = " --set run.output_interval=0.05";
// For the errors: 0.02 tau settling, 0.04 tau of flow.
const std::string kShort =
    " --set fill.settle_time=0.02 --set run.duration=0.04 --set run.output_interval=0.005";

using apps_test::powderflow;
using apps_test::read_text;
using apps_test::shell;

apps_test::Scratch scratch(const std::string& name) { return {"export", name}; }

bool have_liggghts() { return std::system("command -v liggghts >/dev/null 2>&1") == 0; }

// The data file's atoms: LIGGGHTS id -> x, y, z.
std::map<std::int64_t, std::array<double, 3>> data_positions(const fs::path& data) {
  std::ifstream in(data);
  std::map<std::int64_t, std::array<double, 3>> atoms;
  bool in_atoms = false;
  for (std::string line; std::getline(in, line);) {
    if (line == "Atoms") {
      in_atoms = true;
      continue;
    }
    if (line == "Velocities") break;
    std::istringstream row(line);
    std::int64_t id;
    int type;
    double d, rho, x, y, z;
    if (in_atoms && row >> id >> type >> d >> rho >> x >> y >> z) atoms[id] = {x, y, z};
  }
  return atoms;
}

double mean_bulk_vx(const io::Frame& f) {
  double sum = 0;
  int n = 0;
  for (std::size_t i = 0; i < f.particles.size(); ++i) {
    if (f.particles.species[i] != io::kBulk) continue;
    sum += f.particles.vx[i];
    ++n;
  }
  return sum / n;
}

TEST(ExportLiggghts, ARestartedDeckContinuesTheTrajectoryFromItsCheckpoint) {
  const auto dir = scratch("restart");
  const fs::path lg = dir / "lg";
  ASSERT_EQ(powderflow("run " + kScene + " -o " + shell_word(dir / "run.h5") + kSettled, dir / "run.txt"), 0)
      << read_text(dir / "run.txt");
  const io::Checkpoint cp = io::H5mdReader((dir / "run.h5").string()).read_checkpoint();
  const io::Frame& state = cp.frame;
  ASSERT_EQ(state.step, 50000);  // the run's end: 0.5 tau of flow at dt = 1e-5
  fs::create_directories(lg);
  // 0.1 tau more, a dump every 0.01 tau.
  ASSERT_EQ(powderflow("export-liggghts --restart " + shell_word(dir / "run.h5") + " -o " +
                           shell_word(lg / "in.scene") + " --set run.duration=0.6 --dump-every 1000",
                       dir / "export.txt"),
            0)
      << read_text(dir / "export.txt");
  const std::string deck = read_text(lg / "in.scene");
  EXPECT_NE(deck.find("reset_timestep 50000\n"), std::string::npos) << deck;
  EXPECT_NE(deck.find("\nrun 10000\n"), std::string::npos) << "to run.duration, less the checkpoint's step";
  EXPECT_NE(read_text(dir / "export.txt").find("--dt 1e-05 --species-map 1=bulk,2=lubricant,3=bed"),
            std::string::npos)
      << read_text(dir / "export.txt");
  // The folder's path holds a space: the command to copy names it as one shell word.
  EXPECT_NE(read_text(dir / "export.txt").find("run:  cd " + shell_word(lg) + " && liggghts -in in.scene\n"),
            std::string::npos)
      << read_text(dir / "export.txt");
  const auto atoms = data_positions(lg / "data.scene");
  ASSERT_EQ(atoms.size(), state.particles.size()) << "the backing wall keeps every particle";
  for (std::size_t i = 0; i < state.particles.size(); ++i) {
    const auto& a = atoms.at(state.particles.id[i] + 1);
    ASSERT_EQ(a[0], state.particles.x[i]) << "17 digits carry the checkpoint's float64 state exactly";
    ASSERT_EQ(a[2], state.particles.z[i]);
  }

  if (!have_liggghts())
    GTEST_SKIP() << "liggghts not installed (apt-get install --no-install-recommends liggghts)";
  ASSERT_EQ(shell("cd " + shell_word(lg) + " && liggghts -in in.scene -log none", dir / "liggghts.txt"), 0)
      << read_text(dir / "liggghts.txt");
  io::LiggghtsDumpOptions options;
  options.time_step = 1e-5;
  options.species_of_type = io::parse_species_map("1=bulk,2=lubricant,3=bed");
  options.lubricant_density = 1e9;  // wrong on purpose: the dump's mass column must win
  const auto frames = io::read_liggghts_dump((lg / "dump.scene").string(), options);
  ASSERT_EQ(frames.size(), 11u) << "steps 50000, 51000, ..., 60000";
  EXPECT_EQ(frames.front().step, 50000);
  EXPECT_NEAR(frames.front().time, state.time, 1e-12);
  EXPECT_NEAR(frames.back().time, 0.6, 1e-12);
  std::map<std::int64_t, std::size_t> at;
  for (std::size_t i = 0; i < frames.front().particles.size(); ++i) at[frames.front().particles.id[i]] = i;
  for (std::size_t i = 0; i < state.particles.size(); ++i) {
    const std::size_t k = at.at(state.particles.id[i] + 1);  // dumps keep LIGGGHTS's ids
    ASSERT_EQ(frames.front().particles.x[k], state.particles.x[i]);
    ASSERT_EQ(frames.front().particles.vx[k], state.particles.vx[i]);
    ASSERT_NEAR(frames.front().particles.mass[k], state.particles.mass[i], 1e-14 * state.particles.mass[i]);
  }

  // Our own continuation over the same 0.1 tau: the contacts change the bulk's mean velocity alike
  // (what differs from the free fall along the chute, g sin 24° t). LIGGGHTS's tangential springs
  // restart from zero and its hertz damping is its own closed form: compared to 5 % (0.8 % seen).
  ASSERT_EQ(powderflow("run --restart " + shell_word(dir / "run.h5") + " -o " + shell_word(dir / "ours.h5") +
                           " --set run.duration=0.6",
                       dir / "ours.txt"),
            0)
      << read_text(dir / "ours.txt");
  const io::H5mdReader ours((dir / "ours.h5").string());
  EXPECT_NEAR(ours.times().back(), 0.6, 1e-12);
  const double free_fall = 0.1 * std::sin(24 * M_PI / 180);  // demo.ini: box.inclination = 24, gravity = 1
  const double by_contacts_ours =
      mean_bulk_vx(ours.read_frame(ours.num_frames() - 1)) - mean_bulk_vx(state) - free_fall;
  const double by_contacts_liggghts = mean_bulk_vx(frames.back()) - mean_bulk_vx(state) - free_fall;
  std::cout << "change of the bulk's mean v_x over 0.1 tau by contacts: ours " << by_contacts_ours
            << ", LIGGGHTS " << by_contacts_liggghts << "\n";
  EXPECT_GT(std::abs(by_contacts_ours), 0.05 * free_fall) << "a contact effect this test can see";
  EXPECT_NEAR(by_contacts_liggghts, by_contacts_ours, 0.05 * std::abs(by_contacts_ours));
}

TEST(ExportLiggghtsArguments, ARestartThatCannotContinueIsAClearError) {
  const auto dir = scratch("restart_bad");
  ASSERT_EQ(powderflow("run " + kScene + " -o " + shell_word(dir / "run.h5") + kShort, dir / "run.txt"), 0)
      << read_text(dir / "run.txt");
  const std::string restart =
      " --restart " + shell_word(dir / "run.h5") + " -o " + shell_word(dir / "in.scene");
  const auto fails_with = [&](const std::string& args, const std::string& message) {
    EXPECT_EQ(powderflow("export-liggghts" + args, dir / "log.txt"), 1) << args;
    EXPECT_NE(read_text(dir / "log.txt").find(message), std::string::npos) << read_text(dir / "log.txt");
    EXPECT_FALSE(fs::exists(dir / "in.scene")) << args;
  };
  fails_with(restart, (dir / "run.h5").string() + ": its checkpoint at t = 0.04 tau already reaches");
  fails_with(restart + " --set run.duration=1 --set run.time_step=2e-5",
             "run.time_step cannot change in a continued deck (the run's is 1e-05 tau)");
  fails_with(" " + kScene + restart + " --set run.duration=1", "give a scene or --restart RUN.h5, not both");
  fails_with(restart + " --set run.duration=1 --unsettled", "--unsettled is for a fill");
  fails_with(restart + " --set run.duration=1 --recycle-height 0.5",
             "--recycle-height: expected a multiple of the state's height above 1");
  std::ofstream(dir / "not.h5") << "not a trajectory\n";
  fails_with(" --restart " + shell_word(dir / "not.h5") + " -o " + shell_word(dir / "in.scene"),
             (dir / "not.h5").string());
}

}  // namespace
}  // namespace powderflow
