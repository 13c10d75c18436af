#include <boost/program_options.hpp>
#include <cmath>
#include <filesystem>
#include <iostream>

#include "apps/command_line.h"
#include "apps/commands.h"
#include "apps/initial_state.h"
#include "io/liggghts_deck.h"
#include "io/scene.h"

namespace po = boost::program_options;

namespace powderflow::apps {

// The initial state is ours, so both engines start from the same particles:
// built from the scene's seed and, by default, settled inside the side walls
// exactly as `powderflow run` does before the flow starts.
int cmd_export_liggghts(const Args& args) {
  po::options_description opts(
      "powderflow export-liggghts SCENE.ini -o DIR/in.scene [--set key=value ...] [--unsettled] [--steps N]");
  std::string scene_path, output;
  std::vector<std::string> overrides;
  std::int64_t steps = -1, dump_every = -1;
  opts.add_options()("help,h", "this help")("scene", po::value(&scene_path), "scene file")(
      "output,o", po::value(&output), "input deck to write; data.scene is written beside it")(
      "set", po::value(&overrides)->composing(), "override a scene key")(
      "unsettled", "export the fill as built, before settling (the flow then starts from it)")(
      "steps", po::value(&steps), "steps to run (default: run.duration / run.time_step)")(
      "dump-every", po::value(&dump_every), "steps between dumps (default: run.output_interval / run.time_step)")(
      "force", "overwrite existing files");
  const auto parsed = parse_options(args, opts, "scene", 1);
  if (!parsed) return 0;
  const po::variables_map& vm = *parsed;
  if (scene_path.empty() || output.empty()) {
    throw std::runtime_error("expected a scene and -o DIR/in.scene (see --help)");
  }
  const io::Scene scene = io::read_scene(scene_path, overrides);
  const auto folder = std::filesystem::path(output).parent_path();
  if (!folder.empty() && !std::filesystem::is_directory(folder)) {
    throw std::runtime_error(folder.string() + ": output folder does not exist");
  }

  const io::Frame initial = settled_initial_state(scene, !vm.count("unsettled"));
  io::LiggghtsDeckOptions deck;
  deck.run_steps = steps;
  deck.dump_every = dump_every;
  io::write_liggghts_deck(scene, initial, output, deck, vm.count("force") > 0);
  std::cout << "wrote " << output << " and " << (folder / deck.data_file).string() << " ("
            << initial.particles.size() << " particles)\n"
            << "run:  cd " << (folder.empty() ? "." : folder.string()) << " && liggghts -in "
            << std::filesystem::path(output).filename().string() << "\n"
            << "  or: mpirun -np 2 liggghts -in " << std::filesystem::path(output).filename().string() << "\n"
            << "then: powderflow analyze " << deck.dump_file << " --out analysis/\n";
  return 0;
}

}  // namespace powderflow::apps
