#include <cstdio>
#include <exception>
#include <iostream>
#include <string>
#include <string_view>

#include "apps/commands.h"
#include "sim/openmp_policy.h"

namespace {

struct Command {
  std::string_view name;
  int (*run)(const powderflow::apps::Args&);
  std::string_view summary;
};

// Only subcommands that are built are listed: no stubs.
constexpr Command kCommands[] = {
    {"analyze", powderflow::apps::cmd_analyze,
     "contacts, coverage, profiles and flow rate of a trajectory (H5MD or LIGGGHTS dumps)"},
    {"check-scene", powderflow::apps::cmd_check_scene,
     "validate a scene file and print it fully resolved"},
    {"export-liggghts", powderflow::apps::cmd_export_liggghts,
     "LIGGGHTS 3.8 input deck + data file of a scene (same initial state) for MPI runs"},
    {"export-vtk", powderflow::apps::cmd_export_vtk,
     "ParaView files (.vtp/.pvd, contact network, XDMF sidecar) from a trajectory"},
    {"info", powderflow::apps::cmd_info,
     "summary of a trajectory: species, frames, steady state, checkpoint, scene"},
    {"merge", powderflow::apps::cmd_merge,
     "one analysis of a run from the analyses of its segments (runs carried across machines)"},
    {"render", powderflow::apps::cmd_render, "off-screen x-z snapshots (PNG) of trajectory frames"},
    {"run", powderflow::apps::cmd_run, "simulate a scene (fill, settle, chute flow) into an H5MD trajectory"},
    {"sweep", powderflow::apps::cmd_sweep,
     "run and analyse a scene over a list of values of one key; report.html/.md (or LIGGGHTS decks)"},
};

void usage(std::ostream& out) {
  out << "usage: powderflow <command> [options]\n\ncommands:\n";
  for (const auto& c : kCommands) {
    out << "  " << c.name << std::string(16 - c.name.size(), ' ') << c.summary << "\n";
  }
  out << "\n'powderflow <command> --help' describes a command's options.\n";
}

}  // namespace

int main(int argc, char** argv) {
  // Only the commands that step the engine (thousands of parallel regions a
  // second) need it; the others skip its 50 ms sample of /proc/stat.
  if (argc >= 2 && (std::string_view(argv[1]) == "run" || std::string_view(argv[1]) == "sweep")) {
    powderflow::sim::choose_openmp_wait_policy(argv);
  }
  if (argc < 2) {
    usage(std::cerr);
    return 2;
  }
  const std::string_view name = argv[1];
  if (name == "--help" || name == "-h" || name == "help") {
    usage(std::cout);
    return 0;
  }
  for (const auto& c : kCommands) {
    if (c.name == name) {
      powderflow::apps::Args args(argv + 2, argv + argc);
      try {
        return c.run(args);
      } catch (const std::exception& e) {
        std::cerr << "powderflow " << name << ": error: " << e.what() << "\n";
        return 1;
      }
    }
  }
  std::cerr << "powderflow: unknown command '" << name << "'\n";
  usage(std::cerr);
  return 2;
}
