// Runs the real powderflow program (POWDERFLOW_BINARY) as a child process for
// the reliability tests: output captured, a wall-clock timeout (a hang is a
// failure, not a stuck test), optional resource limits, and peak RSS.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <functional>
#include <string>
#include <vector>

namespace powderflow::reliability {

struct ProgramResult {
  int exit_code = -1;      // -1 unless the child exited normally
  int signal = 0;          // the signal that ended it, 0 if none
  bool timed_out = false;  // killed by run_program after the timeout
  std::string output;      // stdout and stderr, interleaved
  long max_rss_kib = 0;    // peak resident set size of the child
  double seconds = 0.0;    // wall time
};

struct ProgramOptions {
  std::chrono::milliseconds timeout{60'000};
  // Runs in the child between fork and exec (setrlimit, signal dispositions,
  // setuid); must only call async-signal-safe functions.
  std::function<void()> in_child;
  // Killed with SIGKILL after this delay (a simulated crash), unless < 0.
  std::chrono::milliseconds kill_after{-1};
  std::string working_directory;  // empty: inherit
};

// args excludes the program name; the program is POWDERFLOW_BINARY.
ProgramResult run_program(const std::vector<std::string>& args, const ProgramOptions& options = {});

// The command line as text (for failure messages).
std::string command_text(const std::vector<std::string>& args);

// A fresh empty directory under the system temp dir, removed by the destructor.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& stem);
  ~ScratchDir();
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

// examples/demo.ini shortened for tests: little filling, a short flow.
std::string demo_scene();
std::vector<std::string> short_demo_overrides();

std::string read_text(const std::string& path);
void write_text(const std::string& path, const std::string& text);

}  // namespace powderflow::reliability
