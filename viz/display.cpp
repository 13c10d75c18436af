#include "viz/display.h"

#include <X11/Xlib.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <string>

namespace powderflow::viz {
namespace {

bool display_reachable(const char* name) {
  if (name == nullptr || *name == '\0') return false;
  Display* d = XOpenDisplay(name);
  if (d == nullptr) return false;
  XCloseDisplay(d);
  return true;
}

std::string find_in_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "/usr/bin:/bin";
  std::size_t start = 0;
  while (start <= dirs.size()) {
    const std::size_t end = std::min(dirs.find(':', start), dirs.size());
    const std::filesystem::path candidate = std::filesystem::path(dirs.substr(start, end - start)) / program;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate.string();
    start = end + 1;
  }
  return {};
}

// The Xvfb we started, stopped at exit (also when main returns an error).
pid_t g_xvfb_pid = -1;

void stop_xvfb() {
  if (g_xvfb_pid > 0) {
    ::kill(g_xvfb_pid, SIGTERM);
    ::waitpid(g_xvfb_pid, nullptr, 0);
    g_xvfb_pid = -1;
  }
}

// Reads the display number Xvfb writes to the pipe once it accepts
// connections; gives up after timeout.
std::string read_display_number(int fd, std::chrono::milliseconds timeout) {
  std::string number;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return {};
    pollfd p{fd, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(left.count()));
    if (ready < 0 && errno == EINTR) continue;
    if (ready <= 0) return {};
    char c = 0;
    const ssize_t got = ::read(fd, &c, 1);
    if (got <= 0) return {};  // Xvfb exited before reporting
    if (c == '\n') return number;
    number += c;
  }
}

void start_xvfb(int width, int height) {
  const std::string xvfb = find_in_path("Xvfb");
  if (xvfb.empty()) {
    throw std::runtime_error(
        "no X display for off-screen rendering ($DISPLAY is unset or unreachable) and Xvfb is "
        "not installed: run 'apt-get install xvfb', or run under an X server");
  }
  int fds[2];
  if (::pipe(fds) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  const std::string screen = std::to_string(width) + "x" + std::to_string(height) + "x24";
  const std::string displayfd = std::to_string(fds[1]);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    ::close(fds[0]);
    const int devnull = ::open("/dev/null", O_RDWR);
    if (devnull >= 0) {
      ::dup2(devnull, STDIN_FILENO);
      ::dup2(devnull, STDOUT_FILENO);
      ::dup2(devnull, STDERR_FILENO);
    }
    // Die with the process that started us, even if it is killed without
    // running its exit handlers.
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(0);
    ::execl(xvfb.c_str(), "Xvfb", "-displayfd", displayfd.c_str(), "-screen", "0", screen.c_str(),
            "-nolisten", "tcp", "-noreset", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::close(fds[1]);
  const std::string number = read_display_number(fds[0], std::chrono::seconds(20));
  ::close(fds[0]);
  g_xvfb_pid = pid;
  std::atexit(stop_xvfb);
  if (number.empty()) {
    stop_xvfb();
    throw std::runtime_error("Xvfb (" + xvfb +
                             ") did not start within 20 s; try 'xvfb-run -a powderflow ...'");
  }
  const std::string display = ":" + number;
  ::setenv("DISPLAY", display.c_str(), 1);
  if (!display_reachable(display.c_str())) {
    throw std::runtime_error("started Xvfb on " + display + " but cannot connect to it");
  }
}

}  // namespace

void ensure_display(int min_width, int min_height) {
  static std::mutex mutex;
  std::lock_guard lock(mutex);
  if (g_xvfb_pid > 0 || display_reachable(std::getenv("DISPLAY"))) return;
  start_xvfb(std::max(min_width, 1920), std::max(min_height, 1200));
}

std::mutex& render_mutex() {
  static std::mutex mutex;
  return mutex;
}

}  // namespace powderflow::viz
