// The OpenMP wait policy the engine wants (docs/performance.md, "Threads").
#pragma once

namespace powderflow::sim {

// libgomp reads OMP_WAIT_POLICY once, when the library is loaded (before
// main), so setenv() in main is too late. With the default policy a thread
// waiting at a barrier spins, and on a machine with more runnable jobs than
// cores it burns the time slice its partner needs: 2 threads ran 7x slower
// than 1 here. Call first thing in main: unless the user chose a policy
// (OMP_WAIT_POLICY or GOMP_SPINCOUNT set) or the program runs under valgrind,
// re-executes the program once with OMP_WAIT_POLICY=passive. Returns normally
// otherwise, or if the re-exec fails (the run goes on with the default policy).
void prefer_passive_openmp_wait(char** argv);

}  // namespace powderflow::sim
