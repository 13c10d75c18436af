// powderflow export-vtk: ParaView files from an H5MD trajectory.
#include <boost/program_options.hpp>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>

#include "apps/command_line.h"
#include "apps/commands.h"
#include "apps/frame_selection.h"
#include "apps/output_guard.h"
#include "io/h5md_reader.h"
#include "viz/frame_csv.h"
#include "viz/vtk_export.h"
#include "viz/xdmf_writer.h"

namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace powderflow::apps {
namespace {

std::string numbered(const std::string& stem, std::size_t k) {
  char name[64];
  std::snprintf(name, sizeof name, "%s_%06zu.vtp", stem.c_str(), k);
  return name;
}

}  // namespace

int cmd_export_vtk(const Args& args) {
  po::options_description opts(
      "powderflow export-vtk TRAJ.h5 [--out DIR] [--xdmf] [options]\n"
      "Writes DIR/particles.pvd + DIR/particles_KKKKKK.vtp (one per frame; open the .pvd in\n"
      "ParaView, Point Gaussian or Glyph scaled by 'radius' shows true sizes), optionally\n"
      "DIR/contacts.pvd + contacts_KKKKKK.vtp, and with --xdmf the sidecar TRAJ.xmf next to\n"
      "TRAJ.h5 (ParaView opens the trajectory itself through it)");
  std::string trajectory, out;
  std::optional<std::string> frames;
  std::size_t every = 1;
  std::string coverage, coordination, contacts;
  opts.add_options()("help,h", "this help")("trajectory", po::value(&trajectory), "H5MD trajectory")(
      "out", po::value(&out), "output directory for .vtp/.pvd")(
      "xdmf", "write TRAJ.xmf next to the trajectory")("force", "overwrite existing output files")("frames", po::value<std::string>(),
                                                       "frames a:b (0-based, b excluded; a: or :b)")(
      "every", po::value(&every)->default_value(1), "every K-th frame of the range")(
      "coverage", po::value(&coverage),
      "per-particle CSV with columns id,coverage and frame, step or time (analyze: coverage_particles.csv)")(
      "coordination", po::value(&coordination),
      "per-particle CSV with columns id,coordination [frame|step|time]")(
      "contacts", po::value(&contacts),
      "contact pairs (particle ids id_i,id_j or i,j): one CSV [frame|step|time], or the directory of "
      "contacts_STEP.csv from analyze --contacts");
  const auto parsed = parse_options(args, opts, "trajectory", 1);
  if (!parsed) return 0;
  const po::variables_map& vm = *parsed;
  if (vm.count("frames")) frames = vm["frames"].as<std::string>();
  if (trajectory.empty())
    throw std::runtime_error("expected a trajectory: powderflow export-vtk TRAJ.h5 --out DIR");
  const bool xdmf = vm.count("xdmf") > 0;
  if (out.empty() && !xdmf) throw std::runtime_error("nothing to do: give --out DIR and/or --xdmf");
  if (out.empty() && (!coverage.empty() || !coordination.empty() || !contacts.empty())) {
    throw std::runtime_error("--coverage, --coordination and --contacts need --out DIR");
  }

  const io::H5mdReader reader(trajectory);
  const bool force = vm.count("force") > 0;
  if (xdmf) {
    const fs::path xmf = fs::path(trajectory).replace_extension(".xmf");
    refuse_existing({xmf}, force);
    viz::write_xdmf(viz::xdmf_layout(reader, fs::path(trajectory).filename().string()), xmf);
    std::cout << "wrote " << xmf.string() << " (" << reader.num_frames() << " frames)\n";
  }
  if (out.empty()) return 0;

  const auto selected = select_frames(frames, every, reader.num_frames());
  struct NamedCsv {
    std::string name;
    viz::FrameCsv csv;
  };
  std::vector<NamedCsv> scalars;
  if (!coverage.empty()) scalars.push_back({"coverage", viz::FrameCsv(coverage, {"id", "coverage"})});
  if (!coordination.empty()) {
    scalars.push_back({"coordination", viz::FrameCsv(coordination, {"id", "coordination"})});
  }
  // Contacts: one CSV for every frame, or the directory `powderflow analyze
  // --contacts` writes (contacts_STEP.csv per analysed instant).
  const bool contact_dir = !contacts.empty() && fs::is_directory(contacts);
  std::optional<viz::ContactCsv> contact_csv;
  if (!contacts.empty() && !contact_dir) contact_csv.emplace(contacts);

  const fs::path dir(out);
  {
    std::vector<fs::path> outputs{dir / "particles.pvd"};
    if (!contacts.empty()) outputs.push_back(dir / "contacts.pvd");
    for (const std::size_t k : selected) {
      outputs.push_back(dir / numbered("particles", k));
      if (!contacts.empty()) outputs.push_back(dir / numbered("contacts", k));
    }
    refuse_existing(outputs, force);
  }
  std::vector<viz::PvdEntry> particle_entries, contact_entries;
  for (const std::size_t k : selected) {
    const io::Frame frame = reader.read_frame(k);
    std::vector<viz::PointScalar> extra;
    for (const auto& s : scalars) {
      extra.push_back({s.name, viz::particle_values(s.csv, k, frame)});
    }
    const std::string name = numbered("particles", k);
    viz::write_particles_vtp(frame, extra, dir / name);
    particle_entries.push_back({frame.time, name});
    std::optional<std::vector<viz::ContactPair>> pairs;
    if (contact_csv) pairs = contact_csv->pairs(k, frame);
    const fs::path step_file = fs::path(contacts) / ("contacts_" + std::to_string(frame.step) + ".csv");
    if (contact_dir && fs::exists(step_file)) pairs = viz::ContactCsv(step_file).pairs(k, frame);
    if (pairs) {
      const std::string contact_name = numbered("contacts", k);
      viz::write_contacts_vtp(frame, *pairs, dir / contact_name);
      contact_entries.push_back({frame.time, contact_name});
    }
  }
  viz::write_pvd(particle_entries, dir / "particles.pvd");
  std::cout << "wrote " << selected.size() << " frames to " << (dir / "particles.pvd").string() << "\n";
  if (!contacts.empty()) {
    if (contact_entries.empty()) {
      throw std::runtime_error(contacts + ": no contact list for any selected frame (expected " +
                               (contact_dir ? "files contacts_STEP.csv" : "rows for them") + ")");
    }
    viz::write_pvd(contact_entries, dir / "contacts.pvd");
    std::cout << "wrote contact networks of " << contact_entries.size() << " frames to "
              << (dir / "contacts.pvd").string() << "\n";
  }
  return 0;
}

}  // namespace powderflow::apps
