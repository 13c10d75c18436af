// Morton (Z-order) keys and orders: nearby positions get nearby keys, so
// particles stored in key order share cache lines with their neighbours.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace powderflow::sim {

// Key of a position quantised on cells of size `cell` (coordinates relative
// to the lowest corner, >= 0): 21 bits per axis interleaved.
std::uint64_t morton_key(double x, double y, double z, double cell);

// Indices 0..n-1 sorted by the Morton key of (x, y, z) on cells of size
// `cell`, ties by index: a total order, the same on every machine.
std::vector<std::uint32_t> morton_order(const std::vector<double>& x, const std::vector<double>& y,
                                        const std::vector<double>& z, double cell);

}  // namespace powderflow::sim
