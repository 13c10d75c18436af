// The OpenMP wait policy the engine wants (docs/performance.md, "Threads").
#pragma once

namespace powderflow::sim {

// libgomp reads its wait policy once, when the library is loaded (before
// main), so setenv() in main is too late. A thread waiting at a barrier
// spins by default (GOMP_SPINCOUNT 300000): on a machine with more runnable
// jobs than cores it burns the time slice its partner needs (2 threads ran 7x
// slower than 1 here), while sleeping at once (passive) costs a futex wake-up
// per parallel region, which on an idle machine took half the 2-thread gain.
// Call first thing in main: unless the user chose a policy (OMP_WAIT_POLICY or
// GOMP_SPINCOUNT set) or the program runs under valgrind, the program
// re-executes itself once with GOMP_SPINCOUNT=kShortSpin when every core was
// idle over a 50 ms sample of /proc/stat, else with OMP_WAIT_POLICY=passive.
// Returns normally otherwise, or if the re-exec fails (default policy).
inline constexpr const char* kShortSpin = "2000";
void choose_openmp_wait_policy(char** argv);

}  // namespace powderflow::sim
