#include "apps/stop_signal.h"

#include <unistd.h>

#include <csignal>
#include <cstring>

namespace powderflow::apps {
namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
const char* g_message = "";

void on_stop_signal(int signo) {
  g_signal.store(signo);
  g_stop.store(true);
  std::signal(signo, SIG_DFL);
  [[maybe_unused]] const auto n = ::write(STDERR_FILENO, g_message, std::strlen(g_message));
}

}  // namespace

const std::atomic<bool>* stop_on_signals(const char* message) {
  g_message = message;
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  return &g_stop;
}

int stop_signal() { return g_signal.load(); }

}  // namespace powderflow::apps
