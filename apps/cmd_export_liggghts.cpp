#include <boost/program_options.hpp>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "apps/command_line.h"
#include "apps/commands.h"
#include "apps/initial_state.h"
#include "io/h5md_reader.h"
#include "io/liggghts_deck.h"
#include "io/scene.h"
#include "io/shell_word.h"

namespace po = boost::program_options;

namespace powderflow::apps {
namespace {

struct ContinuedState {
  io::Scene scene;
  io::Frame frame;
};

// The full-precision state of a trajectory's last checkpoint and the scene the trajectory holds.
ContinuedState continued_state(const std::string& path, const std::vector<std::string>& overrides) {
  const io::H5mdReader reader(path);
  if (!reader.has_checkpoint()) {
    throw std::runtime_error(path + ": no checkpoint to continue from (a run writes one with each frame)");
  }
  const io::SceneRecord& record = reader.scene();
  ContinuedState c{io::parse_scene(record.resolved, record.source, overrides),
                   reader.read_checkpoint().frame};
  const double stored_dt = io::parse_scene(record.resolved, record.source).time_step;
  if (c.scene.time_step != stored_dt) {
    // The deck numbers its steps on from the checkpoint's; times are step x timestep.
    std::ostringstream msg;
    msg << path << ": run.time_step cannot change in a continued deck (the run's is " << stored_dt << " tau)";
    throw std::runtime_error(msg.str());
  }
  return c;
}

}  // namespace

// The initial state is ours, so both engines start from the same particles:
// built from the scene's seed and, by default, settled inside the side walls
// exactly as `powderflow run` does before the flow starts; or, with --restart,
// a trajectory's last checkpoint, so a run too long for this machine goes on in
// LIGGGHTS from where it stands.
int cmd_export_liggghts(const Args& args) {
  po::options_description opts(
      "powderflow export-liggghts SCENE.ini -o DIR/in.scene [--set key=value ...] [--unsettled] [--steps N]\n"
      "powderflow export-liggghts --restart RUN.h5 -o DIR/in.scene [--set key=value ...] [--steps N]");
  std::string scene_path, output, restart;
  std::vector<std::string> overrides;
  std::int64_t steps = -1, dump_every = -1;
  double recycle_height = -1;
  opts.add_options()("help,h", "this help")("scene", po::value(&scene_path), "scene file")(
      "output,o", po::value(&output), "input deck to write; data.scene is written beside it")(
      "set", po::value(&overrides)->composing(), "override a scene key")(
      "unsettled", "export the fill as built, before settling (the flow then starts from it)")(
      "restart", po::value(&restart),
      "start from this trajectory's last checkpoint, with the scene it holds (--set on top); "
      "tangential springs start at zero in LIGGGHTS")(
      "steps", po::value(&steps),
      "steps to run (default: run.duration / run.time_step, less the checkpoint's step with --restart)")(
      "recycle-height", po::value(&recycle_height),
      "bed.drain = recycle on a bare bed: the periodic box's height above the floor, as a multiple of the "
      "exported state's (default 3)")("dump-every", po::value(&dump_every),
                                      "steps between dumps (default: run.output_interval / run.time_step)")(
      "force", "overwrite existing files");
  const auto parsed = parse_options(args, opts, "scene", 1);
  if (!parsed) return 0;
  const po::variables_map& vm = *parsed;
  if (!restart.empty() && !scene_path.empty()) {
    throw std::runtime_error("give a scene or --restart RUN.h5, not both (the trajectory holds its scene)");
  }
  if (!restart.empty() && vm.count("unsettled")) {
    throw std::runtime_error("--unsettled is for a fill; --restart starts from the trajectory's checkpoint");
  }
  if ((scene_path.empty() && restart.empty()) || output.empty()) {
    throw std::runtime_error("expected a scene (or --restart RUN.h5) and -o DIR/in.scene (see --help)");
  }
  const ContinuedState continued = restart.empty() ? ContinuedState{} : continued_state(restart, overrides);
  const io::Scene scene = restart.empty() ? io::read_scene(scene_path, overrides) : continued.scene;
  const auto folder = std::filesystem::path(output).parent_path();
  if (!folder.empty() && !std::filesystem::is_directory(folder)) {
    throw std::runtime_error(folder.string() + ": output folder does not exist");
  }

  const io::Frame initial =
      restart.empty() ? settled_initial_state(scene, !vm.count("unsettled")) : continued.frame;
  io::LiggghtsDeckOptions deck;
  deck.run_steps = steps;
  deck.dump_every = dump_every;
  if (!restart.empty()) {
    deck.first_step = initial.step;
    if (steps < 0) deck.run_steps = std::llround(scene.duration / scene.time_step) - initial.step;
    if (steps < 0 && deck.run_steps <= 0) {
      std::ostringstream msg;
      msg << restart << ": its checkpoint at t = " << initial.time
          << " tau already reaches run.duration = " << scene.duration
          << " tau; give --steps N or --set run.duration=...";
      throw std::runtime_error(msg.str());
    }
  }
  if (vm.count("recycle-height") && !(recycle_height > 1)) {
    std::ostringstream msg;
    msg << "--recycle-height: expected a multiple of the state's height above 1, got " << recycle_height;
    throw std::runtime_error(msg.str());
  }
  deck.recycle_height_factor = recycle_height;
  io::write_liggghts_deck(scene, initial, output, deck, vm.count("force") > 0);
  if (const auto box = io::liggghts_recycle_box(scene, initial, deck)) {
    std::cout << "bed.drain = recycle: z periodic from " << box->floor << " to " << box->ceiling
              << "; what falls through the floor is set down on the flow every " << box->every
              << " steps (thermo's flow_top must stay below " << box->slab_bottom << ")\n";
  }
  std::cout << "wrote " << output << " and " << (folder / deck.data_file).string() << " ("
            << initial.particles.size() << " particles)\n"
            << "run:  cd " << (folder.empty() ? "." : io::shell_word(folder)) << " && liggghts -in "
            << io::shell_word(std::filesystem::path(output).filename()) << "\n"
            << "  or: mpirun -np 2 liggghts -in " << io::shell_word(std::filesystem::path(output).filename())
            << "\n"
            << "then: powderflow analyze " << io::shell_word(deck.dump_file) << " --dt " << scene.time_step
            << " --species-map 1=bulk,2=lubricant,3=bed --out analysis/\n";
  return 0;
}

}  // namespace powderflow::apps
