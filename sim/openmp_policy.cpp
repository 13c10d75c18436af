#include "sim/openmp_policy.h"

#include <unistd.h>

#include <cstdlib>
#include <cstring>

namespace powderflow::sim {

void prefer_passive_openmp_wait(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr || std::getenv("GOMP_SPINCOUNT") != nullptr) return;
  // Under valgrind /proc/self/exe is the valgrind tool, which refuses to be
  // started directly: keep the default policy there.
  const char* preload = std::getenv("LD_PRELOAD");
  if (preload != nullptr && std::strstr(preload, "vgpreload") != nullptr) return;
  if (setenv("OMP_WAIT_POLICY", "passive", 1) != 0) return;
  execv("/proc/self/exe", argv);  // only returns on failure
  unsetenv("OMP_WAIT_POLICY");
}

}  // namespace powderflow::sim
