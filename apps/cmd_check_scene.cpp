#include <boost/program_options.hpp>
#include <iostream>

#include "apps/command_line.h"
#include "apps/commands.h"
#include "io/scene.h"

namespace po = boost::program_options;

namespace powderflow::apps {

int cmd_check_scene(const Args& args) {
  po::options_description opts("powderflow check-scene SCENE.ini [--set key=value ...]");
  std::string path;
  std::vector<std::string> overrides;
  opts.add_options()("help,h", "this help")("keys", "print every scene key as a Markdown table and exit")("scene", po::value(&path), "scene file")(
      "set", po::value(&overrides)->composing(), "override a key, e.g. --set run.time_step=1e-4");
  const auto parsed = parse_options(args, opts, "scene", 1);
  if (!parsed) return 0;
  const po::variables_map& vm = *parsed;
  if (vm.count("keys")) {
    std::cout << "| key | unit | default | allowed | meaning |\n| --- | --- | --- | --- | --- |\n";
    for (const auto& k : io::scene_keys()) std::cout << io::markdown_row(k);
    return 0;
  }
  if (path.empty()) throw std::runtime_error("expected a scene file: powderflow check-scene SCENE.ini");
  const io::Scene scene = io::read_scene(path, overrides);
  std::cout << "# " << path << ": valid; " << scene.bulk.count << " bulk, " << scene.lubricant.count
            << " lubricant particles\n"
            << io::to_ini(scene);
  return 0;
}

}  // namespace powderflow::apps
