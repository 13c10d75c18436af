// A settled start state shared by the benchmarks: the io::Frame written raw
// (native doubles, exact), so powderflow re-reads bit for bit the state the
// LIGGGHTS deck was written from. Bench-private; not a powderflow format.
#pragma once

#include <cstdint>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/frame.h"

namespace powderflow::bench {

inline constexpr std::uint64_t kStateMagic = 0x706673746174653FULL;  // "pfstate?"

template <class T>
void write_vector(std::ofstream& out, const std::vector<T>& v) {
  const std::uint64_t n = v.size();
  out.write(reinterpret_cast<const char*>(&n), sizeof n);
  out.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
}

template <class T>
void read_vector(std::ifstream& in, std::vector<T>& v, const std::string& path) {
  std::uint64_t n = 0;
  in.read(reinterpret_cast<char*>(&n), sizeof n);
  if (!in || n > (std::uint64_t{1} << 32))
    throw std::runtime_error(path + ": truncated or not a bench state");
  v.resize(n);
  in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
  if (!in) throw std::runtime_error(path + ": truncated bench state");
}

template <class Stream, class F>
void for_each_array(Stream& s, io::ParticleArrays& a, F&& f) {
  f(s, a.id);
  f(s, a.species);
  for (auto* v : {&a.radius, &a.mass, &a.x, &a.y, &a.z, &a.vx, &a.vy, &a.vz, &a.wx, &a.wy, &a.wz}) f(s, *v);
}

inline void write_state(const std::string& path, io::Frame frame) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw std::runtime_error(path + ": cannot write");
  out.write(reinterpret_cast<const char*>(&kStateMagic), sizeof kStateMagic);
  out.write(reinterpret_cast<const char*>(&frame.box), sizeof frame.box);
  for_each_array(out, frame.particles, [](std::ofstream& o, const auto& v) { write_vector(o, v); });
  if (!out) throw std::runtime_error(path + ": write failed");
}

inline io::Frame read_state(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot read (run the settle step first)");
  std::uint64_t magic = 0;
  in.read(reinterpret_cast<char*>(&magic), sizeof magic);
  if (magic != kStateMagic) throw std::runtime_error(path + ": not a bench state");
  io::Frame frame;
  in.read(reinterpret_cast<char*>(&frame.box), sizeof frame.box);
  for_each_array(in, frame.particles, [&](std::ifstream& i, auto& v) { read_vector(i, v, path); });
  return frame;
}

}  // namespace powderflow::bench
