// Reader for LIGGGHTS / LAMMPS `dump custom` text files, plain or gzip, one or
// many frames per file, streamed frame by frame (memory holds one frame).
//
// Each frame is
//   ITEM: TIMESTEP / step / ITEM: NUMBER OF ATOMS / n /
//   ITEM: BOX BOUNDS f1 f2 f3 / 3 lines "lo hi" / ITEM: ATOMS col... / n lines
// Required columns, in any order: id type x y z vx vy vz radius (x|xu, y|yu,
// z|zu accepted); optional: omegax omegay omegaz, mass. Box flags "pp" mark a
// periodic axis. Triclinic boxes and scaled coordinates are rejected.
//
// Errors name the file and the line. A file that ends inside a frame (a run
// killed mid-write) is not an error: that last frame is dropped, next()
// returns false and truncation_warning() says what was dropped.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/frame.h"

namespace powderflow::io {

class LiggghtsDumpError : public std::runtime_error {
 public:
  LiggghtsDumpError(const std::string& file, std::int64_t line, const std::string& what);
  const std::string& file() const { return file_; }
  std::int64_t line() const { return line_; }  // 1-based; 0 when not about one line

 private:
  std::string file_;
  std::int64_t line_;
};

struct LiggghtsDumpOptions {
  // LIGGGHTS atom type -> species code (kBulk, kLubricant, kBed). Empty: the
  // species is inferred per frame: radius >= bulk_min_radius is bulk, smaller
  // is lubricant, and bulk-size particles at rest (velocity exactly zero, as
  // frozen particles are dumped) in the bottom layer (centre below the lowest
  // bulk-size centre plus the largest radius) are bed.
  std::map<int, int> species_of_type;
  double bulk_min_radius = 0.25;  // d_p
  double time_step = 1e-5;        // tau per LIGGGHTS step: Frame::time = step * time_step
  // Densities (m_p / d_p^3) give masses when the dump has no mass column.
  double bulk_density = 6.0 / std::numbers::pi;             // m_p = 1 for d = 1
  double lubricant_density = 6.0 / std::numbers::pi / 2.4;  // density reading of "2.4x heavier"
};

// Parses "1=bed,2=bulk,3=lubricant" (species by name or code). Throws
// std::runtime_error naming the offending entry.
std::map<int, int> parse_species_map(const std::string& text);

class LiggghtsDumpReader {
 public:
  explicit LiggghtsDumpReader(const std::string& path, const LiggghtsDumpOptions& options = {});
  LiggghtsDumpReader(LiggghtsDumpReader&&) noexcept;
  LiggghtsDumpReader& operator=(LiggghtsDumpReader&&) noexcept;
  ~LiggghtsDumpReader();

  const std::string& path() const;
  // Reads the next frame into `frame`; false at the end of the file (or at a
  // truncated last frame, see truncation_warning()).
  bool next(Frame& frame);
  // Non-empty when the last frame was incomplete and dropped.
  const std::string& truncation_warning() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The first timestep in a dump file (to order per-frame files), read from its
// header only.
std::int64_t first_liggghts_timestep(const std::string& path);

// Every frame of one file (small files, tests).
std::vector<Frame> read_liggghts_dump(const std::string& path, const LiggghtsDumpOptions& options = {});

}  // namespace powderflow::io
