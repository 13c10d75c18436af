#include "tests/reliability/run_program.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

namespace powderflow::reliability {

ProgramResult run_program(const std::vector<std::string>& args, const ProgramOptions& options) {
  std::vector<std::string> argv_text{POWDERFLOW_BINARY};
  argv_text.insert(argv_text.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_text) argv.push_back(a.data());
  argv.push_back(nullptr);

  int pipe_fds[2];
  if (::pipe2(pipe_fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    ::dup2(pipe_fds[1], STDOUT_FILENO);
    ::dup2(pipe_fds[1], STDERR_FILENO);
    if (!options.working_directory.empty() && ::chdir(options.working_directory.c_str()) != 0) ::_exit(126);
    if (options.in_child) options.in_child();
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  ::close(pipe_fds[1]);

  ProgramResult result;
  const auto deadline = start + options.timeout;
  const auto kill_at = options.kill_after.count() >= 0 ? start + options.kill_after
                                                       : std::chrono::steady_clock::time_point::max();
  bool killed = false, exited = false;
  int status = 0;
  rusage usage{};
  char buffer[4096];
  // Read until the child has exited and the pipe is drained (a grandchild such
  // as render's Xvfb may hold the pipe open: the child's exit ends the loop).
  while (!exited) {
    const auto now = std::chrono::steady_clock::now();
    if (!killed && (now >= kill_at || now >= deadline)) {
      result.timed_out = now >= deadline && now < kill_at;
      ::kill(pid, SIGKILL);
      killed = true;
    }
    pollfd fd{pipe_fds[0], POLLIN, 0};
    if (::poll(&fd, 1, 20) > 0) {
      const ssize_t got = ::read(pipe_fds[0], buffer, sizeof buffer);
      if (got > 0) result.output.append(buffer, static_cast<std::size_t>(got));
      if (got > 0 || (got < 0 && errno == EINTR)) continue;
    }
    exited = ::wait4(pid, &status, WNOHANG, &usage) == pid;
  }
  ::fcntl(pipe_fds[0], F_SETFL, O_NONBLOCK);
  for (ssize_t got; (got = ::read(pipe_fds[0], buffer, sizeof buffer)) > 0;) {
    result.output.append(buffer, static_cast<std::size_t>(got));
  }
  ::close(pipe_fds[0]);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.max_rss_kib = usage.ru_maxrss;
  if (WIFEXITED(status)) result.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) result.signal = WTERMSIG(status);
  return result;
}

std::string command_text(const std::vector<std::string>& args) {
  std::string text = "powderflow";
  for (const auto& a : args) text += " " + a;
  return text;
}

ScratchDir::ScratchDir(const std::string& stem) {
  std::random_device rd;
  path_ = (std::filesystem::temp_directory_path() /
           ("powderflow_" + stem + "_" + std::to_string(::getpid()) + "_" + std::to_string(rd())))
              .string();
  std::filesystem::create_directories(path_);
}

ScratchDir::~ScratchDir() {
  std::error_code ignored;
  std::filesystem::remove_all(path_, ignored);
}

std::string demo_scene() { return std::string(POWDERFLOW_SOURCE_DIR) + "/examples/demo.ini"; }

std::vector<std::string> short_demo_overrides() {
  return {"--set", "fill.settle_time=0.05", "--set", "run.duration=0.1", "--set", "run.output_interval=0.01"};
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path);
}

}  // namespace powderflow::reliability
