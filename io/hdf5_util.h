// Internal helpers over the HDF5 C API for the H5MD writer and reader: RAII
// handles, readable error text, attributes, strings and 1-D/row datasets.
// Not part of powderflow's public interface: only io/*.cpp include it.
#pragma once

#include <hdf5.h>

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "io/frame.h"

namespace powderflow::io::hdf5 {

// Turns off HDF5's automatic error-stack printing (once per process) so users
// see our messages; the stack is still available to last_error().
void silence_errors();

// The innermost description on the current HDF5 error stack ("" if none).
std::string last_error();

// Throws std::runtime_error("<what>: <HDF5 detail>") when status/id < 0.
hid_t check(hid_t id, const std::string& what);

// Owns one HDF5 identifier and closes it with the matching H5?close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, -1)), closer_(o.closer_) {}
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, -1);
      closer_ = o.closer_;
    }
    return *this;
  }
  ~Handle() { reset(); }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  // Gives up ownership without closing (for a close whose status matters).
  hid_t release() { return std::exchange(id_, -1); }
  void reset() {
    if (id_ >= 0 && closer_ != nullptr) closer_(id_);
    id_ = -1;
  }

 private:
  hid_t id_ = -1;
  Closer closer_ = nullptr;
};

template <typename T>
hid_t native_type();
template <>
inline hid_t native_type<double>() {
  return H5T_NATIVE_DOUBLE;
}
template <>
inline hid_t native_type<float>() {
  return H5T_NATIVE_FLOAT;
}
template <>
inline hid_t native_type<std::int64_t>() {
  return H5T_NATIVE_INT64;
}
template <>
inline hid_t native_type<std::int32_t>() {
  return H5T_NATIVE_INT32;
}
template <>
inline hid_t native_type<std::uint8_t>() {
  return H5T_NATIVE_UINT8;
}

bool exists(hid_t loc, const std::string& path);          // link path, each level checked
Handle create_group(hid_t loc, const std::string& path);  // parents created too
Handle open_group(hid_t loc, const std::string& path);
Handle open_dataset(hid_t loc, const std::string& path);

// Attributes (created or overwritten in place; an existing attribute keeps its
// size, which is what SWMR writing allows).
bool has_attribute(hid_t obj, const std::string& name);
void write_attribute(hid_t obj, const std::string& name, const std::vector<std::int32_t>& v);
void write_attribute(hid_t obj, const std::string& name, std::int64_t v);
void write_attribute(hid_t obj, const std::string& name, double v);
void write_attribute(hid_t obj, const std::string& name, const std::vector<double>& v);
void write_attribute(hid_t obj, const std::string& name, const std::string& v);
void write_attribute(hid_t obj, const std::string& name, const std::vector<std::string>& v);
std::vector<std::int64_t> read_int_attribute(hid_t obj, const std::string& name);
std::vector<double> read_double_attribute(hid_t obj, const std::string& name);
std::vector<std::string> read_string_attribute(hid_t obj, const std::string& name);

// Time-independent data: contiguous datasets written once.
void write_string_dataset(hid_t loc, const std::string& name, const std::string& text);
void write_string_dataset(hid_t loc, const std::string& name, const std::vector<std::string>& lines);
std::vector<std::string> read_string_dataset(hid_t loc, const std::string& name);

template <typename T>
void write_vector(hid_t loc, const std::string& name, const std::vector<T>& v, hid_t file_type);
template <typename T>
std::vector<T> read_vector(hid_t dataset, hsize_t first, hsize_t count);

// Extendable dataset with shape [0][row...] (maximum [unlimited][row...]),
// chunked `chunk_rows` rows at a time, optionally shuffle+deflate(level).
Handle create_extendable(hid_t loc, const std::string& name, hid_t file_type, const std::vector<hsize_t>& row,
                         hsize_t chunk_rows, int deflate_level);
std::vector<hsize_t> extent(hid_t dataset);
// Sets the first dimension to `rows` (growing or shrinking).
void set_rows(hid_t dataset, hsize_t rows);
// Writes `count` rows starting at `first`; the dataset must already be that long.
void write_rows(hid_t dataset, hsize_t first, hsize_t count, hid_t mem_type, const void* data);
void read_rows(hid_t dataset, hsize_t first, hsize_t count, hid_t mem_type, void* data);

// Names shared by H5mdWriter and H5mdReader (docs/trajectory-format.md).
namespace layout {
inline constexpr const char* kParticles = "/particles/all";
inline constexpr const char* kBox = "/particles/all/box";
inline constexpr const char* kPosition = "/particles/all/position";
inline constexpr const char* kVelocity = "/particles/all/velocity";
inline constexpr const char* kAngularVelocity = "/particles/all/angular_velocity";
inline constexpr const char* kKineticEnergy = "/observables/kinetic_energy";
// Sampled with kinetic_energy (its step and time are hard links); since 1.1.
inline constexpr const char* kDrainCrossings = "/observables/drain_crossings";
inline constexpr const char* kParameters = "/parameters";
inline constexpr const char* kPowderflow = "/powderflow";
inline constexpr const char* kCheckpoint = "/powderflow/checkpoint";
inline constexpr const char* kFormatVersion = "powderflow_format_version";  // on "/"
inline constexpr const char* kFlushedFrames = "flushed_frames";             // on kPowderflow
inline constexpr const char* kFlushedSamples = "flushed_kinetic_energy_samples";
inline constexpr const char* kSteadyStateTime = "steady_state_time";  // on kKineticEnergy
inline constexpr const char* kLatestSlot = "latest";                  // on kCheckpoint
inline constexpr int kCheckpointSlots = 2;
// Checkpoint slot arrays (kCheckpoint/slot_<i>/<name>).
inline constexpr const char* kParticleDoubles[] = {"radius", "mass", "x",  "y",  "z", "vx",
                                                   "vy",     "vz",   "wx", "wy", "wz"};
inline constexpr const char* kHistoryDoubles[] = {"sx", "sy", "sz"};
// The arrays named above, in the same order (P is ParticleArrays or const).
template <typename P>
auto particle_doubles(P& p) {
  return std::array{&p.radius, &p.mass, &p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz};
}
template <typename H>
auto history_doubles(H& h) {
  return std::array{&h.sx, &h.sy, &h.sz};
}
}  // namespace layout

// The simulation box of an H5MD file (layout::kBox: lower_corner, edges, boundary).
Box read_box(hid_t file);

}  // namespace powderflow::io::hdf5
