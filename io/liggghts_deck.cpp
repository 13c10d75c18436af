#include "io/liggghts_deck.h"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>

namespace powderflow::io {

namespace {

std::string num(double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest exact round trip
  return std::string(buf, r.ptr);
}

// LIGGGHTS peratomtypepair: N then the row-major N x N matrix (must be symmetric).
template <class Get>
std::string type_pair_matrix(Get get) {
  std::string s = std::to_string(kNumSpecies);
  for (int a = 0; a < kNumSpecies; ++a) {
    for (int b = 0; b < kNumSpecies; ++b) {
      s += ' ';  // two appends, not " " + num(): GCC 12 warns falsely (-Wrestrict, bug 105329) on that
      s += num(get(a, b));
    }
  }
  return s;
}

void check_expressible(const Scene& scene) {
  if (scene.normal_model != NormalModel::kHertz) {
    throw std::runtime_error(
        "export-liggghts: contact.normal_model = hertz-stiffness is not exported (LIGGGHTS's hertz/stiffness takes "
        "raw k and gamma per pair); use contact.normal_model = hertz");
  }
  if (scene.tangential_model != TangentialModel::kLiggghts) {
    throw std::runtime_error(
        "export-liggghts: contact.tangential_model = lammps has no LIGGGHTS equivalent; use liggghts");
  }
}

}  // namespace

std::optional<double> liggghts_drain_floor(const Scene& scene, const Frame& frame) {
  if (scene.bed_backing_wall) return std::nullopt;
  const std::optional<double> bottom = bed_bottom(frame.particles);
  if (!bottom) return std::nullopt;
  return *bottom - scene.bed_drain_depth;
}

std::optional<LiggghtsRecycleBox> liggghts_recycle_box(const Scene& scene, const Frame& frame,
                                                       const LiggghtsDeckOptions& options) {
  if (scene.bed_drain != DrainFate::kRecycle) return std::nullopt;
  const std::optional<double> floor = liggghts_drain_floor(scene, frame);
  if (!floor) return std::nullopt;
  const auto& p = frame.particles;
  double top = *floor, r_max = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.species[i] == kBed || p.z[i] < *floor) continue;
    top = std::max(top, p.z[i] + p.radius[i]);
    r_max = std::max(r_max, p.radius[i]);
  }
  if (r_max == 0) return std::nullopt;  // nothing to recycle
  // Across the periodic boundary the bed sits bed.drain_depth above the ceiling.
  if (scene.bed_drain_depth < r_max) {
    throw std::runtime_error(
        "export-liggghts: bed.drain = recycle makes the deck's z periodic, so bed.drain_depth (" +
        num(scene.bed_drain_depth) + " d_p) must be at least the largest mobile radius (" + num(r_max) +
        " d_p): a particle coming back at the top would touch the bed's underside across the "
        "boundary");
  }
  LiggghtsRecycleBox box;
  box.floor = *floor;
  box.ceiling =
      *floor + (options.recycle_height_factor > 0 ? options.recycle_height_factor : 3.0) * (top - *floor);
  // Two of the largest diameters: between re-entries (0.05 tau) a particle falling at up to 40 d_p/tau stays
  // in it.
  box.slab_bottom = box.ceiling - 4 * r_max;
  if (!(box.slab_bottom > top)) {
    throw std::runtime_error(
        "export-liggghts: bed.drain = recycle: the re-entry slab at the box's top (z > " +
        num(box.slab_bottom) + ") reaches the frame's particles (top " + num(top) +
        "); raise the box's height factor");
  }
  box.every = options.recycle_every > 0 ? options.recycle_every
                                        : std::max<std::int64_t>(1, std::llround(0.05 / scene.time_step));
  return box;
}

std::string liggghts_data_text(const Frame& frame, std::optional<double> floor,
                               std::optional<double> ceiling) {
  const auto& p = frame.particles;
  const auto kept = [&](std::size_t i) { return !floor || p.species[i] == kBed || !(p.z[i] < *floor); };
  std::ostringstream out;
  double z_lo = floor ? *floor : frame.box.lo[2], z_hi = frame.box.hi[2];
  std::size_t count = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!kept(i)) continue;
    ++count;
    if (!floor) z_lo = std::min(z_lo, p.z[i] - p.radius[i]);
    z_hi = std::max(z_hi, p.z[i] + p.radius[i]);
  }
  if (ceiling) z_hi = *ceiling;
  out << "LIGGGHTS data file written by powderflow (types: 1 bulk, 2 lubricant, 3 bed; atom ID = id + 1)\n\n"
      << count << " atoms\n"
      << kNumSpecies << " atom types\n\n"
      << num(frame.box.lo[0]) << " " << num(frame.box.hi[0]) << " xlo xhi\n"
      << num(frame.box.lo[1]) << " " << num(frame.box.hi[1]) << " ylo yhi\n"
      << num(z_lo) << " " << num(z_hi) << " zlo zhi\n\nAtoms\n\n";
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!kept(i)) continue;
    const double d = 2 * p.radius[i];
    const double density = p.mass[i] / (M_PI / 6 * d * d * d);
    out << p.id[i] + kLiggghtsIdOffset << " " << p.species[i] + 1 << " " << num(d) << " " << num(density) << " " << num(p.x[i]) << " "
        << num(p.y[i]) << " " << num(p.z[i]) << "\n";
  }
  out << "\nVelocities\n\n";
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!kept(i)) continue;
    out << p.id[i] + kLiggghtsIdOffset << " " << num(p.vx[i]) << " " << num(p.vy[i]) << " " << num(p.vz[i]) << " " << num(p.wx[i]) << " "
        << num(p.wy[i]) << " " << num(p.wz[i]) << "\n";
  }
  return out.str();
}

std::string liggghts_input_text(const Scene& scene, const Frame& initial, const LiggghtsDeckOptions& options) {
  check_expressible(scene);
  const std::int64_t run_steps =
      options.run_steps >= 0 ? options.run_steps : std::llround(scene.duration / scene.time_step);
  const std::int64_t dump_every = options.dump_every > 0
                                      ? options.dump_every
                                      : std::max<std::int64_t>(1, std::llround(scene.output_interval / scene.time_step));
  const double skin = options.skin > 0 ? options.skin : 0.4 * scene.lubricant.diameter;
  const double theta = scene.inclination_deg * M_PI / 180;
  bool any_bed = false;
  for (auto s : initial.particles.species) any_bed = any_bed || s == kBed;
  // rolling_friction cdt only when a pair has it: the paper's decks stay as they were.
  const bool rolling = has_rolling_friction(scene);
  const char* rolling_model = rolling ? " rolling_friction cdt" : "";
  const bool drain = liggghts_drain_floor(scene, initial).has_value();
  const std::optional<LiggghtsRecycleBox> recycle = liggghts_recycle_box(scene, initial, options);

  std::ostringstream in;
  in << "# LIGGGHTS 3.8 input written by powderflow from scene '" << scene.name << "' (" << scene.source
     << ")\n"
     << "# Run: liggghts -in in.scene   or   mpirun -np 2 liggghts -in in.scene\n"
     << "# Units are the scene's reduced units (d_p = m_p = g = 1) under `units lj`.\n"
     << "# Mapping (docs/liggghts.md): one Young's modulus and Poisson ratio for every type;\n"
     << "# restitution, friction, SJKR cohesion energy density (and CDT rolling friction) per type pair;\n"
     << "# types 1 bulk, 2 lubricant, 3 bed.\n\n"
     << "atom_style granular\natom_modify map array\n"
     << (recycle ? "# bed.drain = recycle (docs/liggghts.md): z is periodic from the floor z = " +
                       num(recycle->floor) +
                       " (bed bottom - bed.drain_depth)\n# to z = " + num(recycle->ceiling) +
                       ": what falls through the floor comes back at the top, and the re-entry step below\n"
                       "# sets it down at rest above the flow.\nboundary p p p\n"
         : drain ? "# Open below the bed (bed.backing_wall = false): what falls out of the chute is\n"
                   "# lost at the fixed floor z = bed bottom - bed.drain_depth, as powderflow drains it.\n"
                   "boundary p p fm\n"
                 : "boundary p p m\n")
     << "newton off\n"
     << "communicate single vel yes\nunits lj\nprocessors * 1 1\n\n"
     << "read_data " << options.data_file << "\n\n"
     << "neighbor " << num(skin) << " bin\nneigh_modify delay 0\n\n"
     << "fix m1 all property/global youngsModulus peratomtype " << num(scene.youngs_modulus) << " "
     << num(scene.youngs_modulus) << " " << num(scene.youngs_modulus) << "\n"
     << "fix m2 all property/global poissonsRatio peratomtype " << num(scene.poisson_ratio) << " "
     << num(scene.poisson_ratio) << " " << num(scene.poisson_ratio) << "\n"
     << "fix m3 all property/global coefficientRestitution peratomtypepair "
     << type_pair_matrix([&](int a, int b) {
          // bed-bed never interacts; LIGGGHTS still wants a valid value there.
          if (a == kBed && b == kBed) return scene.pair[kBulk][kBed].restitution;
          return options.restitution_set ? options.restitution[a][b] : scene.pair[a][b].restitution;
        })
     << "\n"
     << "fix m4 all property/global coefficientFriction peratomtypepair "
     << type_pair_matrix([&](int a, int b) {
          return a == kBed && b == kBed ? scene.pair[kBulk][kBed].friction : scene.pair[a][b].friction;
        })
     << "\n"
     << "fix m5 all property/global cohesionEnergyDensity peratomtypepair "
     << type_pair_matrix(
            [&](int a, int b) { return a == kBed && b == kBed ? 0.0 : scene.pair[a][b].cohesion; })
     << "\n";
  if (rolling) {
    in << "fix m6 all property/global coefficientRollingFriction peratomtypepair "
       << type_pair_matrix(
              [&](int a, int b) { return a == kBed && b == kBed ? 0.0 : scene.pair[a][b].rolling_friction; })
       << "\n";
  }
  in << "\npair_style gran model hertz tangential history cohesion "
     << (scene.cohesion_model == CohesionModel::kSjkr ? "sjkr" : "sjkr2") << rolling_model
     << (scene.tangential_reduce ? " tangential_reduce on" : "") << "\npair_coeff * *\n\n"
     << "timestep " << num(scene.time_step) << "\n\n";
  if (options.first_step > 0) {
    in << "# Continues a powderflow trajectory from its state at step " << options.first_step
       << "; LIGGGHTS's tangential springs start at zero.\nreset_timestep " << options.first_step << "\n\n";
  }
  in << "group bed type 3\ngroup mobile subtract all bed\n"
     << "fix integrate mobile nve/sphere\n";
  if (scene.gravity > 0) {
    in << "fix gravity mobile gravity " << num(scene.gravity) << " vector " << num(std::sin(theta)) << " 0 "
       << num(-std::cos(theta)) << "\n";
  }
  if (scene.bed_backing_wall && any_bed) {
    in << "# Backing wall at the bed centres' height, on mobile particles only (bed material, type 3).\n"
       << "fix backing mobile wall/gran model hertz tangential history cohesion "
       << (scene.cohesion_model == CohesionModel::kSjkr ? "sjkr" : "sjkr2") << rolling_model
       << " primitive type 3 zplane 0.0\n";
  }
  std::string reentry;  // the command run between chunks of `every` steps
  if (recycle) {
    double r_type[2] = {0, 0}, r_max = 0;  // largest radius of bulk and lubricant
    for (std::size_t i = 0; i < initial.particles.size(); ++i) {
      const int s = initial.particles.species[i];
      if (s == kBed) continue;
      r_type[s] = std::max(r_type[s], initial.particles.radius[i]);
      r_max = std::max(r_max, initial.particles.radius[i]);
    }
    // frac(a id + b step) with irrational a, b: a different, repeatable draw per particle and
    // step, as the engine hashes (seed, id, step), without LIGGGHTS's per-atom random().
    const auto draw = [](const char* a, const char* b) {
      const std::string arg = std::string("id*") + a + "+step*" + b;
      return "(" + arg + "-floor(" + arg + "))";
    };
    const Box& b = initial.box;
    in << "\n# Re-entry: every " << recycle->every
       << " steps each particle in the slab at the box's top (come back through the floor)\n"
       << "# is stopped and set down at an (x, y) drawn from its id and the step, its centre 2-4 of its\n"
       << "# radii above the flow's top: the highest centre of a particle touching another, or of a bulk\n"
       << "# sphere, plus the largest mobile radius. Lubricant in flight (an earlier re-entry still\n"
       << "# falling) does not count, or re-entries would stack ever higher. The engine re-enters at once,\n"
       << "# 2 radii above the highest top of a particle touching another, lifted clear of what it "
          "overlaps.\n"
       << "region reentry block INF INF INF INF " << num(recycle->slab_bottom) << " INF units box\n"
       << "region chute block INF INF INF INF INF " << num(recycle->slab_bottom) << " units box\n"
       << "group bulk type 1\n"
       << "compute touching all contact/atom\n"
       << "variable touching_z atom z*(c_touching>0)-1e30*(c_touching==0)\n"
       << "compute touching_top mobile reduce max v_touching_z\n"
       << "# (thermo evaluates it at every chunk's last step, so it is current for the re-entry)\n"
       << "variable bulk_top equal bound(bulk,zmax,chute)\n"
       << "variable flow_top equal "
          "(c_touching_top>v_bulk_top)*c_touching_top+(c_touching_top<=v_bulk_top)*v_bulk_top\n"
       << "variable reentry_x atom " << num(b.lo[0]) << "+" << num(b.length(0)) << "*"
       << draw("0.6180339887498949", "0.7548776662466927") << "\n"
       << "variable reentry_y atom " << num(b.lo[1]) << "+" << num(b.length(1)) << "*"
       << draw("0.5698402909980532", "0.3247179572447460") << "\n"
       << "variable reentry_z atom v_flow_top+" << num(r_max) << "+(2+2*"
       << draw("0.4142135623730950", "0.2360679774997897") << ")*(" << num(r_type[kBulk]) << "*(type==1)+"
       << num(r_type[kLubricant]) << "*(type==2))\n";
    reentry =
        "\"set region reentry vx 0 vy 0 vz 0 omegax 0 omegay 0 omegaz 0 x v_reentry_x y v_reentry_y z "
        "v_reentry_z\"";
  }
  in << "\ncompute ke mobile ke\nthermo_style custom step atoms c_ke" << (recycle ? " v_flow_top" : "")
     << "\nthermo " << options.thermo_every << "\nthermo_modify lost ignore norm no\n\n"
     << "# Full precision: contact counts from dumps need it (docs/analysis.md); the masses, so that\n"
     << "# the kinetic energy read back needs no density reading.\n"
     << "dump traj all custom " << dump_every << " " << options.dump_file
     << " id type x y z vx vy vz omegax omegay omegaz radius mass\n"
     << "dump_modify traj sort id format \"%d %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g "
        "%.17g\"\n\n";
  if (!recycle || run_steps < recycle->every) {
    in << "run " << run_steps << "\n";
  } else {
    // pre no: a chunk's setup skips the neighbour build, since the moved particles touch nothing;
    // the next step's displacement check rebuilds the list (and migrates them between ranks).
    const std::int64_t rest = run_steps % recycle->every;
    in << "run " << run_steps - rest << " pre no post no every " << recycle->every << " " << reentry << "\n";
    if (rest > 0) in << "run " << rest << " post no\n";
  }
  return in.str();
}

void write_liggghts_deck(const Scene& scene, const Frame& initial, const std::string& input_path,
                         const LiggghtsDeckOptions& options, bool overwrite) {
  namespace fs = std::filesystem;
  const std::string input = liggghts_input_text(scene, initial, options);  // validates first
  const fs::path data_path = fs::path(input_path).parent_path() / options.data_file;
  for (const fs::path& p : {fs::path(input_path), data_path}) {
    if (!overwrite && fs::exists(p)) {
      throw std::runtime_error(p.string() + ": exists; pass --force to overwrite");
    }
  }
  auto write = [](const fs::path& p, const std::string& text) {
    const fs::path tmp = p.string() + ".tmp";
    {
      std::ofstream out(tmp, std::ios::binary);
      if (!out) throw std::runtime_error(p.string() + ": cannot write (check the folder exists and is writable)");
      out << text;
      out.flush();
      if (!out) throw std::runtime_error(p.string() + ": write failed (disk full?)");
    }
    fs::rename(tmp, p);  // never leave a half-written deck under the final name
  };
  const std::optional<LiggghtsRecycleBox> recycle = liggghts_recycle_box(scene, initial, options);
  write(data_path, liggghts_data_text(initial, liggghts_drain_floor(scene, initial),
                                      recycle ? std::optional<double>(recycle->ceiling) : std::nullopt));
  write(input_path, input);
}

}  // namespace powderflow::io
