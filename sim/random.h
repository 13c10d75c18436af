// splitmix64: a tiny, portable generator, so one seed gives one state on
// every platform (std distributions are implementation-defined).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>

namespace powderflow::sim {

class Random {
 public:
  explicit Random(std::uint64_t seed) : state_(seed) {}
  // A generator for one (seed, a, b), e.g. (scene seed, particle id, step):
  // draws that need no stored state, so a restart repeats them.
  static Random keyed(std::uint64_t seed, std::uint64_t a, std::uint64_t b) {
    return Random(seed ^ Random(a ^ Random(b).next()).next());
  }
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  double normal() {                                                           // Box-Muller
    const double u = 1.0 - uniform(), v = uniform();
    return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * std::numbers::pi * v);
  }
  std::size_t index(std::size_t n) { return static_cast<std::size_t>(uniform() * static_cast<double>(n)); }

 private:
  std::uint64_t state_;
};

}  // namespace powderflow::sim
