// The powderflow program run through the shell for the end-to-end command tests (apps/, analyze):
// its output to a log file, and a scratch folder per build (two checkouts testing at once must not
// share one).
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <sstream>
#include <string>
#include <system_error>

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
// names a path in it quote that path (a checkout or TMPDIR may hold one). Removed when the test that
// made it passed (a suite run leaves ~150 MB otherwise); kept, and named, when it failed.
class Scratch {
 public:
  Scratch(const std::string& test, const std::string& name)
      : dir_(fs::temp_directory_path() / ("powderflow_" + test + "_test_" + build_tag() + " " + name)) {
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  ~Scratch() {
    if (::testing::Test::HasFailure()) {
      std::cerr << "kept for inspection: " << dir_ << "\n";
      return;
    }
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;

  // Only a named Scratch converts: `fs::path dir = scratch(...)` would remove the folder at once.
  operator const fs::path&() const& { return dir_; }
  operator const fs::path&() const&& = delete;
  fs::path operator/(const fs::path& rest) const { return dir_ / rest; }

 private:
  fs::path dir_;
};

}  // namespace powderflow::apps_test
