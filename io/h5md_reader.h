// Reads H5MD trajectories written by H5mdWriter, frame by frame with
// hyperslab reads (memory does not grow with the number of frames). Opens
// files of live runs and of crashed runs alike, seeing every flushed frame.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "io/frame.h"
#include "io/h5md_writer.h"
#include "io/scene.h"

namespace powderflow::io {

// A scalar time series such as /observables/kinetic_energy.
struct TimeSeries {
  std::vector<std::int64_t> step;
  std::vector<double> time;  // tau
  std::vector<double> value;
};

class H5mdReader {
 public:
  // Opens `path`. Throws H5mdError (with the path in the message) for a
  // missing file, a file that is not HDF5, HDF5 that is not H5MD, H5MD not
  // written by powderflow, a truncated file, or a newer major format version.
  explicit H5mdReader(const std::string& path);
  // Movable, not copyable; the file closes with the reader.
  H5mdReader(H5mdReader&&) noexcept;
  H5mdReader& operator=(H5mdReader&&) noexcept;
  ~H5mdReader();

  const std::string& path() const;  // as given to the constructor
  std::size_t num_frames() const;  // flushed, complete frames
  std::size_t num_particles() const;
  const std::vector<std::int64_t>& steps() const;  // one per frame
  const std::vector<double>& times() const;        // tau, one per frame

  // Time-independent particle data and box (the same in every frame).
  const std::vector<std::string>& species_names() const;
  const std::vector<std::int64_t>& ids() const;
  const std::vector<std::int32_t>& species() const;
  const std::vector<double>& radii() const;
  const std::vector<double>& masses() const;
  const Box& box() const;
  bool has_angular_velocity() const;
  Precision precision() const;  // storage of the time-series values
  int compression() const;      // deflate level of the position values, 0 = none

  // Frame k (0-based), read with one hyperslab per quantity.
  Frame read_frame(std::size_t k) const;
  // Frames [first, first + count); throws if the range exceeds num_frames().
  std::vector<Frame> read_frames(std::size_t first, std::size_t count) const;

  // How the run was made (see SceneRecord).
  const SceneRecord& scene() const;
  TimeSeries kinetic_energy() const;
  // Cumulative count of drain-plane crossings (frozen or re-inserted), sampled
  // with kinetic_energy; empty for a file older than format 1.1.
  std::optional<TimeSeries> drain_crossings() const;
  std::optional<double> steady_state_time() const;  // tau; empty if not reached

  bool has_checkpoint() const;
  // The latest complete checkpoint; throws H5mdError if there is none.
  Checkpoint read_checkpoint() const;

  // "major.minor" of the powderflow trajectory format, and the creator version.
  std::string format_version() const;
  std::string creator_version() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace powderflow::io
