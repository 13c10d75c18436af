// Reads per-frame tables written by `powderflow analyze` (per-particle values
// such as coordination or coverage, and contact pair lists) without loading
// the whole file: the constructor indexes where each frame's rows are, rows()
// parses one frame on demand.
//
// Format: comma-separated, first line a header naming the columns; '#' lines
// are comments. An optional column `frame` holds the trajectory frame index
// (0-based, as in `powderflow export-vtk --frames`); without it every row
// applies to every frame. Cells must be numbers; other columns are ignored.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "io/frame.h"

namespace powderflow::viz {

class FrameCsv {
 public:
  // Throws if the file cannot be read or lacks one of the columns.
  FrameCsv(std::filesystem::path path, std::vector<std::string> columns);

  bool has_frame_column() const { return frame_column_ >= 0; }
  // The columns (in constructor order) of frame k's rows; empty columns when
  // the file has no rows for k.
  std::vector<std::vector<double>> rows(std::int64_t frame) const;

 private:
  struct Span {
    std::streamoff begin = 0, end = 0;
    std::int64_t first_line = 0;
  };
  std::filesystem::path path_;
  std::vector<std::string> names_;
  std::vector<int> column_index_;
  int frame_column_ = -1;
  int num_columns_ = 0;
  std::map<std::int64_t, std::vector<Span>> spans_;
};

// Per-particle values from a FrameCsv opened with columns {"id", quantity},
// aligned with frame.particles; NaN for particles the CSV does not list.
std::vector<double> particle_values(const FrameCsv& csv, std::int64_t frame_index, const io::Frame& frame);

}  // namespace powderflow::viz
