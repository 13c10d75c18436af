// Memory a run of a scene needs, estimated before anything is allocated, so
// `powderflow run` can refuse a scene that does not fit instead of being
// killed by the out-of-memory killer hours later. Derivation and the
// measurements that check it: docs/reliability.md, "Limits".
#pragma once

#include <cstdint>
#include <optional>

#include "io/scene.h"

namespace powderflow::sim {

struct MemoryEstimate {
  std::int64_t particles = 0;  // bed + bulk + lubricant
  double bytes_per_particle = 0.0;
  double fixed_bytes = 0.0;  // program, libraries, HDF5 caches
  double total_bytes = 0.0;
};

// Peak resident memory of run_chute(scene): engine arrays, neighbour list,
// contact history, the frames held for output and checkpoints, HDF5 buffers.
// An upper estimate (pairs counted at dense packing).
MemoryEstimate estimate_memory(const io::Scene& scene);
double estimate_memory_bytes(const io::Scene& scene);

// MemAvailable from /proc/meminfo, in bytes; empty where it cannot be read.
std::optional<double> available_memory_bytes();

}  // namespace powderflow::sim
