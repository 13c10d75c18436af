// Putting per-particle (or per-entry) arrays into a new order.
#pragma once

#include <cstddef>
#include <vector>

namespace powderflow::sim {

// v[k] = v[order[k]] for every k; order is a permutation of 0..v.size()-1.
template <class T, class Index>
void apply_order(std::vector<T>& v, const std::vector<Index>& order) {
  std::vector<T> sorted(v.size());
  for (std::size_t k = 0; k < order.size(); ++k) sorted[k] = v[static_cast<std::size_t>(order[k])];
  v.swap(sorted);
}

}  // namespace powderflow::sim
