// Writes a run as an H5MD 1.1 trajectory (layout: docs/trajectory-format.md):
// particle time series appended frame by frame, the kinetic-energy series, the
// scene that made the run, and restart checkpoints. Crash-safe: the file is
// written in HDF5 SWMR mode and every flush() leaves a file that H5mdReader
// opens after a SIGKILL, with every flushed frame and the last complete
// checkpoint intact.
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/frame.h"
#include "io/scene.h"

namespace powderflow::io {

// Any failure reading or writing a trajectory; the message names the file.
class H5mdError : public std::runtime_error {
 public:
  H5mdError(const std::string& path, const std::string& what);
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// Runs `body`, turning any other failure into an H5mdError naming the file
// (used by the writer and the reader around every HDF5 call sequence).
template <typename F>
auto guarded(const std::string& path, F&& body) {
  try {
    return body();
  } catch (const H5mdError&) {
    throw;
  } catch (const std::exception& e) {
    throw H5mdError(path, e.what());
  }
}

// Version of powderflow's use of H5MD (groups and attributes beyond the
// standard). Readers reject a newer major version.
inline constexpr int kTrajectoryFormatMajor = 1;
inline constexpr int kTrajectoryFormatMinor = 1;

struct H5mdWriterOptions {
  Precision precision = Precision::kFloat64;  // of position/velocity/angular velocity values
  int compression = 1;                        // shuffle + deflate level 0..9, 0 = none
  std::int64_t flush_every = 1;               // frames between automatic flushes, 0 = only flush()/close()
  bool overwrite = false;                     // replace an existing file (the --force flag)
  bool fsync = false;                         // fsync after each flush: survive power loss, not just a kill
  std::string author;                         // /h5md/author name; empty = $USER

  // precision, compression and flush_every as the scene's [run] section sets them.
  static H5mdWriterOptions from_scene(const Scene& scene);
};

// How a run was made, stored verbatim under /parameters.
struct SceneRecord {
  std::string source;                  // scene file path
  std::string text;                    // scene file text, verbatim
  std::vector<std::string> overrides;  // "section.key=value" applied on top
  std::string resolved;                // to_ini(scene): every key resolved

  static SceneRecord from_scene(const Scene& scene);
};

class H5mdWriter {
 public:
  // Creates `path`. The particle set (ids, species, radii, masses, box,
  // species names, whether angular velocity is stored) is taken from
  // `static_data` and fixed for the whole file; static_data is not appended as
  // a frame. Throws H5mdError if the file exists and !options.overwrite.
  H5mdWriter(const std::string& path, const SceneRecord& scene, const Frame& static_data,
             const H5mdWriterOptions& options);
  // Same, with the scene's texts taken from `scene` (resolved via to_ini).
  H5mdWriter(const std::string& path, const Scene& scene, const Frame& static_data,
             const H5mdWriterOptions& options);

  // Reopens a trajectory written by this class (possibly after a crash) to
  // continue it: unflushed frames/samples past the last flush are dropped,
  // everything flushed is kept, and appends continue after the last frame.
  // Precision and compression come from the file; flush_every and fsync from
  // `options`. The file must not be open for writing by a live process.
  static H5mdWriter open_append(const std::string& path, const H5mdWriterOptions& options = {});

  // Movable (the file stays open in the moved-to writer), not copyable.
  H5mdWriter(H5mdWriter&&) noexcept;
  H5mdWriter& operator=(H5mdWriter&&) noexcept;
  ~H5mdWriter();  // close(), swallowing errors: call close() to see them

  // Appends one frame. Particle count, ids order, box and the
  // angular-velocity flag must match the static data; steps must increase.
  void append(const Frame& frame);
  // Appends one sample to /observables/kinetic_energy and, where the file has
  // it (format 1.1 on), /observables/drain_crossings: how many times a mobile
  // particle has crossed the drain plane so far (steps must increase).
  void append_observables(std::int64_t step, double time, double kinetic_energy,
                          std::int64_t drain_crossings);
  // Records when steady state began (tau); NaN = not reached.
  void set_steady_state_time(double time);
  // Writes a restart checkpoint (full float64 state, contact history, engine
  // state) into the slot not holding the latest one, flushes it, then marks it
  // latest and flushes again: a crash at any moment leaves a valid checkpoint.
  void write_checkpoint(const Checkpoint& checkpoint);
  // Makes everything appended so far survive a crash of this process.
  void flush();
  // Flushes and closes the file; further calls throw. Idempotent.
  void close();

  // Frames and kinetic-energy samples in the file, flushed or not.
  std::size_t num_frames() const;
  std::size_t num_kinetic_energy_samples() const;
  std::int64_t last_step() const;  // of the last frame, -1 if none
  const std::string& path() const;  // as given to the constructor

 private:
  struct Impl;
  explicit H5mdWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace powderflow::io
