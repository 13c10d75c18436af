#include <algorithm>
#include <boost/program_options.hpp>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <limits>
#include <sstream>

#include "apps/command_line.h"
#include "apps/commands.h"
#include "io/h5md_reader.h"

namespace po = boost::program_options;

namespace powderflow::apps {

namespace {

std::string range_text(double lo, double hi) {
  std::ostringstream s;
  s << std::setprecision(6) << lo;
  if (hi != lo) s << " .. " << hi;
  return s.str();
}

void print_species(const io::H5mdReader& r, std::ostream& out) {
  const auto& names = r.species_names();
  struct Row {
    std::size_t count = 0;
    double r_min = std::numeric_limits<double>::infinity();
    double r_max = -std::numeric_limits<double>::infinity();
  };
  std::vector<Row> rows(names.size());
  for (std::size_t i = 0; i < r.num_particles(); ++i) {
    Row& row = rows.at(static_cast<std::size_t>(r.species()[i]));
    ++row.count;
    row.r_min = std::min(row.r_min, r.radii()[i]);
    row.r_max = std::max(row.r_max, r.radii()[i]);
  }
  out << "species:\n  " << std::left << std::setw(12) << "name" << std::right << std::setw(10) << "count"
      << "  radius (d_p)\n";
  for (std::size_t s = 0; s < names.size(); ++s) {
    out << "  " << std::left << std::setw(12) << names[s] << std::right << std::setw(10) << rows[s].count
        << "  " << (rows[s].count > 0 ? range_text(rows[s].r_min, rows[s].r_max) : "-") << "\n";
  }
}

void print_frames(const io::H5mdReader& r, std::ostream& out) {
  const auto& t = r.times();
  const auto& steps = r.steps();
  out << "frames: " << r.num_frames();
  if (t.empty()) {
    out << "\n";
    return;
  }
  out << ", t = " << range_text(t.front(), t.back()) << " tau (steps "
      << range_text(static_cast<double>(steps.front()), static_cast<double>(steps.back())) << ")";
  if (t.size() >= 2) {
    double d_min = std::numeric_limits<double>::infinity(), d_max = 0.0;
    for (std::size_t k = 1; k < t.size(); ++k) {
      d_min = std::min(d_min, t[k] - t[k - 1]);
      d_max = std::max(d_max, t[k] - t[k - 1]);
    }
    // Frame times are multiples of the time step: allow its rounding.
    const bool regular = d_max - d_min <= 1e-9 * std::max(1.0, std::abs(t.back()));
    out << ", output interval " << (regular ? range_text(d_min, d_min) : range_text(d_min, d_max)) << " tau"
        << (regular ? "" : " (irregular)");
  }
  out << "\n";
}

}  // namespace

int cmd_info(const Args& args) {
  po::options_description opts("powderflow info TRAJECTORY.h5");
  std::string path;
  opts.add_options()("help,h", "this help")("trajectory", po::value(&path), "H5MD trajectory");
  const auto parsed = parse_options(args, opts, "trajectory", 1, "Prints species, particle counts, frames, time span, output interval,\nsteady state, checkpoint and the resolved scene of a trajectory.\n");
  if (!parsed) return 0;
  if (path.empty()) throw std::runtime_error("expected a trajectory: powderflow info RUN.h5");

  const io::H5mdReader r(path);
  std::ostream& out = std::cout;
  out << path << ": powderflow trajectory format " << r.format_version()
      << " (H5MD 1.1), written by powderflow " << r.creator_version() << "\n";
  out << "particles: " << r.num_particles() << " (values "
      << (r.precision() == io::Precision::kFloat32 ? "float32" : "float64") << ", "
      << (r.compression() > 0 ? "deflate " + std::to_string(r.compression()) : "uncompressed")
      << (r.has_angular_velocity() ? ", with angular velocity" : ", no angular velocity") << ")\n";
  print_species(r, out);
  const io::Box& b = r.box();
  out << "box: ";
  for (int a = 0; a < 3; ++a) {
    out << (a > 0 ? " x " : "") << "[" << b.lo[a] << ", " << b.hi[a] << ")"
        << (b.periodic[a] ? " periodic" : " open");
  }
  out << " d_p\n";
  print_frames(r, out);
  const io::TimeSeries ke = r.kinetic_energy();
  out << "kinetic energy: " << ke.value.size() << " samples";
  if (!ke.value.empty()) {
    out << ", last " << ke.value.back() << " m_p g d_p at t = " << ke.time.back() << " tau";
  }
  out << "\n";
  if (const auto crossings = r.drain_crossings(); crossings && !crossings->value.empty()) {
    out << "drain-plane crossings: " << crossings->value.back() << " by t = " << crossings->time.back()
        << " tau\n";
  }
  const auto steady = r.steady_state_time();
  out << "steady state: "
      << (steady ? "reached at t = " + range_text(*steady, *steady) + " tau" : "not reached") << "\n";
  if (r.has_checkpoint()) {
    const io::Checkpoint cp = r.read_checkpoint();
    out << "checkpoint: step " << cp.frame.step << ", t = " << cp.frame.time << " tau, "
        << cp.frame.particles.size() << " particles, " << cp.history.size() << " contacts\n";
  } else {
    out << "checkpoint: none\n";
  }
  const io::SceneRecord& scene = r.scene();
  out << "scene: " << (scene.source.empty() ? "(unnamed)" : scene.source);
  for (std::size_t i = 0; i < scene.overrides.size(); ++i) {
    out << (i == 0 ? ", overrides: " : " ") << scene.overrides[i];
  }
  out << "\n# resolved scene parameters\n" << scene.resolved;
  if (!scene.resolved.empty() && scene.resolved.back() != '\n') out << "\n";
  return 0;
}

}  // namespace powderflow::apps
