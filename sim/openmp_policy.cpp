#include "sim/openmp_policy.h"

#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>

namespace powderflow::sim {
namespace {

// (idle, total) jiffies summed over all cores, from the first line of /proc/stat.
bool read_cpu_times(unsigned long long& idle, unsigned long long& total) {
  std::ifstream in("/proc/stat");
  std::string cpu;
  unsigned long long v[8] = {};
  if (!(in >> cpu) || cpu != "cpu") return false;
  for (auto& x : v) {
    if (!(in >> x)) return false;
  }
  idle = v[3] + v[4];  // idle + iowait
  total = 0;
  for (auto x : v) total += x;
  return true;
}

// True when the other processes left (almost) every core idle over 50 ms.
bool cores_are_free() {
  unsigned long long idle0 = 0, total0 = 0, idle1 = 0, total1 = 0;
  if (!read_cpu_times(idle0, total0)) return false;
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  if (!read_cpu_times(idle1, total1) || total1 <= total0) return false;
  const double idle_cores = static_cast<double>(idle1 - idle0) / static_cast<double>(total1 - total0) *
                            static_cast<double>(std::thread::hardware_concurrency());
  return idle_cores > static_cast<double>(std::thread::hardware_concurrency()) - 0.5;
}

}  // namespace

void choose_openmp_wait_policy(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr || std::getenv("GOMP_SPINCOUNT") != nullptr) return;
  // Under valgrind /proc/self/exe is the valgrind tool, which refuses to be
  // started directly: keep the default policy there.
  const char* preload = std::getenv("LD_PRELOAD");
  if (preload != nullptr && std::strstr(preload, "vgpreload") != nullptr) return;
  const bool free = std::thread::hardware_concurrency() > 1 && cores_are_free();
  const int set = free ? setenv("GOMP_SPINCOUNT", kShortSpin, 1) : setenv("OMP_WAIT_POLICY", "passive", 1);
  if (set != 0) return;
  execv("/proc/self/exe", argv);  // only returns on failure
  unsetenv(free ? "GOMP_SPINCOUNT" : "OMP_WAIT_POLICY");
}

}  // namespace powderflow::sim
