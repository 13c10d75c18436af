// The powderflow program run through the shell for the apps/ end-to-end tests: its output to a
// log file, and a scratch folder per build (two checkouts testing at once must not share one).
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include "io/shell_word.h"

namespace powderflow::apps_test {

namespace fs = std::filesystem;
using io::shell_word;

// Exit status of `cmd` run by the shell, stdout and stderr to `log`; -1 when it did not exit.
inline int shell(const std::string& cmd, const fs::path& log) {
  const int status = std::system((cmd + " > " + shell_word(log) + " 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

inline int powderflow(const std::string& args, const fs::path& log) {
  return shell(shell_word(POWDERFLOW_BINARY) + " " + args, log);
}

inline std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// This build's tag in folder names.
inline std::string build_tag() {
  return std::to_string(std::hash<std::string>{}(POWDERFLOW_BINARY) % 1000000);
}

// An empty folder TEMP/powderflow_<test>_test_<build> <name>: the space makes every command that
// names a path in it quote that path (a checkout or TMPDIR may hold one).
inline fs::path scratch(const std::string& test, const std::string& name) {
  const auto dir = fs::temp_directory_path() / ("powderflow_" + test + "_test_" + build_tag() + " " + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

}  // namespace powderflow::apps_test
