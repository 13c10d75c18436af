// An XDMF 2 sidecar (TRAJ.xmf) so ParaView's "Xdmf Reader" opens an H5MD
// trajectory directly: a temporal collection with one Polyvertex grid per
// frame whose geometry and attributes are HyperSlab references into the
// H5MD datasets (no data is copied).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "io/h5md_reader.h"

namespace powderflow::viz {

// One H5MD dataset exposed to ParaView. A time-dependent dataset has shape
// [frames][particles][components] (components dimension absent when 1); a
// fixed one [particles][components].
struct XdmfField {
  std::string name;      // "position" becomes the geometry; others attributes
  std::string dataset;   // e.g. /particles/all/position/value
  int components = 1;    // 1 (scalar) or 3 (vector)
  bool integer = false;  // NumberType Int instead of Float
  int precision = 8;     // bytes per value
  bool time_dependent = true;
};

struct XdmfLayout {
  std::string h5_file;  // as referenced from the .xmf (relative to it)
  std::int64_t num_particles = 0;
  std::vector<double> times;      // one per frame, tau
  std::vector<XdmfField> fields;  // must contain "position"
};

// Throws if there is no 3-component "position" field or a field has other
// than 1 or 3 components.
void write_xdmf(const XdmfLayout& layout, const std::filesystem::path& path);

// The datasets of a powderflow H5MD trajectory (docs/trajectory-format.md):
// position, velocity, angular_velocity (if stored) per frame; id, radius,
// mass and species fixed. h5_file is how the .xmf will name the trajectory.
XdmfLayout xdmf_layout(const io::H5mdReader& reader, const std::string& h5_file);

}  // namespace powderflow::viz
