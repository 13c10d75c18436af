// Reads per-frame tables written by `powderflow analyze` (per-particle values
// such as coverage, contact pair lists) without loading the whole file: the
// constructor indexes where each frame's rows are, rows() parses one frame on
// demand.
//
// Format: comma-separated, first line a header naming the columns; '#' lines
// are comments; cells used must be numbers (nan allowed), other columns are
// ignored. Rows belong to a trajectory frame through the first of these
// columns the file has: `frame` (0-based index, as in export-vtk --frames),
// `step`, or `time` (tau, matched to 1e-8 relative: write it with at least 9
// significant digits; `powderflow analyze` writes 10). Without any of them
// every row applies to every frame.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "io/frame.h"
#include "viz/vtk_export.h"

namespace powderflow::viz {

class FrameCsv {
 public:
  enum class Key { kNone, kFrame, kStep, kTime };

  // Throws if the file cannot be read or lacks one of the columns.
  FrameCsv(std::filesystem::path path, std::vector<std::string> columns);

  // The header's column names; throws if the file cannot be read or is empty.
  static std::vector<std::string> header(const std::filesystem::path& path);

  Key key() const { return key_; }
  // The columns (in constructor order) of the rows for trajectory frame
  // `frame_index`, whose data is `frame`; empty columns when there are none.
  std::vector<std::vector<double>> rows(std::size_t frame_index, const io::Frame& frame) const;

 private:
  struct Span {
    std::streamoff begin = 0, end = 0;
    std::int64_t first_line = 0;
  };
  std::filesystem::path path_;
  std::vector<std::string> names_;
  std::vector<int> column_index_;
  Key key_ = Key::kNone;
  int key_column_ = -1;
  int num_columns_ = 0;
  std::map<double, std::vector<Span>> spans_;  // by key value
};

// Per-particle values from a FrameCsv opened with columns {"id", quantity},
// aligned with frame.particles; NaN for particles the CSV does not list.
std::vector<double> particle_values(const FrameCsv& csv, std::size_t frame_index, const io::Frame& frame);

// A contact pair list: particle ids in columns id_i,id_j (as `powderflow
// analyze --contacts` writes) or i,j. With an `overlap` column only rows with
// overlap = 1 are contacts (the analysis list also holds near misses within
// its gap tolerance); `gap` (d_p) is kept when present.
class ContactCsv {
 public:
  explicit ContactCsv(const std::filesystem::path& path);
  std::vector<ContactPair> pairs(std::size_t frame_index, const io::Frame& frame) const;

 private:
  ContactCsv(const std::filesystem::path& path, const std::vector<std::string>& header);
  bool has_overlap_ = false, has_gap_ = false;
  FrameCsv csv_;
};

}  // namespace powderflow::viz
