// Subcommands of the powderflow program. Each is a thin layer over the
// libraries: parse options, call io/sim/analysis/viz, report.
#pragma once

#include <string>
#include <vector>

namespace powderflow::apps {

// args excludes the program name and the subcommand name.
using Args = std::vector<std::string>;

int cmd_analyze(const Args& args);
int cmd_check_scene(const Args& args);
int cmd_export_liggghts(const Args& args);
int cmd_export_vtk(const Args& args);
int cmd_info(const Args& args);
int cmd_merge(const Args& args);
int cmd_render(const Args& args);
int cmd_run(const Args& args);
int cmd_sweep(const Args& args);

}  // namespace powderflow::apps
