#include "tests/reliability/trajectory_fixture.h"

#include <gtest/gtest.h>

#include "tests/reliability/run_program.h"

namespace powderflow::reliability {

const std::string& demo_trajectory() {
  static const ScratchDir dir("fixture");
  static const std::string path = [] {
    const std::string out = dir.file("demo.h5");
    const std::vector<std::string> args{"run", demo_scene(), "-o", out, "--quiet",
                                        "--set", "fill.settle_time=0.05", "--set", "run.duration=0.02",
                                        "--set", "run.output_interval=0.01"};
    const ProgramResult r = run_program(args);
    if (r.exit_code != 0) ADD_FAILURE() << command_text(args) << "\n" << r.output;
    return out;
  }();
  return path;
}

}  // namespace powderflow::reliability
