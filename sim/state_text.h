// Exact text encoding of doubles (C99 hex floats) for the engine's opaque
// checkpoint state: restoring gives back every bit.
#pragma once

#include <charconv>
#include <stdexcept>
#include <string>
#include <system_error>

namespace powderflow::sim {

inline std::string hex_double(double v) {
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::hex);
  return std::string(buf, r.ptr);
}

inline double parse_hex_double(const std::string& s) {
  double v = 0.0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v, std::chars_format::hex);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size()) {
    throw std::runtime_error("checkpoint: '" + s + "' is not a hex float");
  }
  return v;
}

}  // namespace powderflow::sim
