// Deterministic frames and checkpoints for the H5MD tests: every value is a
// hash of (frame, particle, component), so a reader can check any frame it
// gets without keeping the writer's copy, and values use all 52 mantissa bits
// (a bitwise comparison would catch any rounding).
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "io/frame.h"

namespace powderflow::io::test {

inline std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Uniform in [0, 1) with 53 random bits.
inline double unit(std::uint64_t key) { return static_cast<double>(splitmix64(key) >> 11) * 0x1.0p-53; }

inline double value(std::int64_t step, std::size_t i, int component) {
  return unit((static_cast<std::uint64_t>(step) * 1000003ull + i) * 16 + component);
}

// n particles in the 5 x 5 x 10 d_p box; step k, time k * 1e-3.
inline Frame make_frame(std::size_t n, std::int64_t step) {
  Frame f;
  f.step = step;
  f.time = 1e-3 * static_cast<double>(step);
  f.box.lo = {0.0, 0.0, -0.5};
  f.box.hi = {5.0, 5.0, 9.5};
  ParticleArrays& p = f.particles;
  p.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    p.id[i] = 1000 + static_cast<std::int64_t>(i);
    p.species[i] = static_cast<std::int32_t>(i % kNumSpecies);
    p.radius[i] = p.species[i] == kLubricant ? 0.05 : 0.5 + 0.075 * (unit(i) - 0.5);
    p.mass[i] = 8.0 * p.radius[i] * p.radius[i] * p.radius[i];
    p.x[i] = 5.0 * value(step, i, 0);
    p.y[i] = 5.0 * value(step, i, 1);
    p.z[i] = 10.0 * value(step, i, 2) - 0.5;
    p.vx[i] = 2.0 * value(step, i, 3) - 1.0;
    p.vy[i] = 2.0 * value(step, i, 4) - 1.0;
    p.vz[i] = 2.0 * value(step, i, 5) - 1.0;
    p.wx[i] = 20.0 * value(step, i, 6) - 10.0;
    p.wy[i] = 20.0 * value(step, i, 7) - 10.0;
    p.wz[i] = 20.0 * value(step, i, 8) - 10.0;
  }
  return f;
}

inline Checkpoint make_checkpoint(std::size_t n, std::int64_t step) {
  Checkpoint cp;
  cp.frame = make_frame(n, step);
  const std::size_t contacts = 3 + static_cast<std::size_t>(step % 7) * 11;
  ContactHistory& h = cp.history;
  for (std::size_t c = 0; c < contacts; ++c) {
    h.id_i.push_back(1000 + static_cast<std::int64_t>(c));
    h.id_j.push_back(1001 + static_cast<std::int64_t>(c + step % 5));
    h.sx.push_back(value(step, c, 9) * 1e-3);
    h.sy.push_back(value(step, c, 10) * 1e-3);
    h.sz.push_back(value(step, c, 11) * 1e-3);
  }
  cp.engine_state = "rng " + std::to_string(splitmix64(step)) + std::string(1, '\0') + "tail";
  return cp;
}

template <typename T>
bool bitwise_equal(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// Empty string if equal, else the first differing quantity.
inline std::string frame_difference(const Frame& a, const Frame& b) {
  if (a.step != b.step) return "step";
  if (std::memcmp(&a.time, &b.time, sizeof(double)) != 0) return "time";
  if (a.box.lo != b.box.lo || a.box.hi != b.box.hi || a.box.periodic != b.box.periodic) return "box";
  if (a.species_names != b.species_names) return "species names";
  if (a.has_angular_velocity != b.has_angular_velocity) return "angular velocity flag";
  const ParticleArrays &p = a.particles, &q = b.particles;
  if (!bitwise_equal(p.id, q.id)) return "id";
  if (!bitwise_equal(p.species, q.species)) return "species";
  const std::vector<double> ParticleArrays::*fields[] = {
      &ParticleArrays::radius, &ParticleArrays::mass, &ParticleArrays::x,  &ParticleArrays::y,
      &ParticleArrays::z,      &ParticleArrays::vx,   &ParticleArrays::vy, &ParticleArrays::vz,
      &ParticleArrays::wx,     &ParticleArrays::wy,   &ParticleArrays::wz};
  const char* names[] = {"radius", "mass", "x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz"};
  for (int i = 0; i < 11; ++i) {
    if (!a.has_angular_velocity && i >= 8) break;
    if (!bitwise_equal(p.*fields[i], q.*fields[i])) return names[i];
  }
  return "";
}

// A fresh directory under /tmp, removed by the destructor.
class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_(std::filesystem::temp_directory_path() /
              ("powderflow_" + name + "_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

}  // namespace powderflow::io::test
