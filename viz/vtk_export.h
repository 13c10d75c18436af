// Files for ParaView: one VTK XML PolyData (.vtp) per frame, a .pvd
// collection with the simulation times, and a contact-network .vtp.
// .vtp files are written inline binary + zlib: ParaView 5.11 with Debian's
// expat cannot parse VTK's default appended mode.
#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "io/frame.h"

namespace powderflow::viz {

// An extra per-particle value, aligned with frame.particles (NaN where the
// producer had none, e.g. coverage of a lubricant particle).
struct PointScalar {
  std::string name;
  std::vector<double> values;
};

// Points at the particle centres with one vertex cell each; point arrays
// id, species, radius, velocity, angular_velocity (if the frame has it) and
// the extra scalars; field data TimeValue, step and species_names.
void write_particles_vtp(const io::Frame& frame, const std::vector<PointScalar>& extra,
                         const std::filesystem::path& path);

struct PvdEntry {
  double time = 0.0;  // tau
  std::string file;   // relative to the .pvd
};

// A ParaView collection: opens the series with a time slider.
void write_pvd(const std::vector<PvdEntry>& entries, const std::filesystem::path& path);

// A contact between particles with ids id_i and id_j.
struct ContactPair {
  std::int64_t id_i = 0;
  std::int64_t id_j = 0;
  double gap = std::numeric_limits<double>::quiet_NaN();  // D - r_i - r_j, d_p, if known
};

// Line cells from centre i to the image of j nearest to i, so contacts across
// a periodic boundary are drawn to the image (whose point is then appended
// after the particle centres). Cell arrays: pair_type (code
// min(s_i,s_j) * S + max(s_i,s_j), S = frame.species_names.size(); names in field data
// pair_type_names), periodic (1 if drawn to an image) and, when any pair
// has one, gap. Throws if an id is not in the frame.
void write_contacts_vtp(const io::Frame& frame, const std::vector<ContactPair>& contacts,
                        const std::filesystem::path& path);

}  // namespace powderflow::viz
