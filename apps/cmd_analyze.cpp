// powderflow analyze: contacts, coverage, profiles, flowing layer and flow
// rate of a trajectory (H5MD or LIGGGHTS dumps), time-averaged over the steady
// window with block-averaging error bars. Definitions: docs/analysis.md.
//
// Two streaming passes: the first reads every frame for the kinetic-energy
// series (steady-state detection) and the height range; the second analyses
// the chosen instants. Memory holds one frame plus per-bin accumulators.
#include <algorithm>
#include <boost/program_options.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <tuple>

#include "analysis/averaging/block_average.h"
#include "analysis/averaging/steady_state.h"
#include "analysis/contacts/contacts.h"
#include "analysis/coverage/coverage.h"
#include "analysis/flow/flow.h"
#include "analysis/packing/packing.h"
#include "analysis/profiles/profiles.h"
#include "apps/analysis_plots.h"
#include "apps/analysis_summary.h"
#include "apps/command_line.h"
#include "apps/commands.h"
#include "apps/output_guard.h"
#include "io/h5md_reader.h"
#include "io/json.h"
#include "io/liggghts_dump.h"

namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace powderflow::apps {

namespace {

using analysis::BlockAverager;
using analysis::BlockEstimate;

bool is_hdf5(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open file");
  char signature[8] = {};
  in.read(signature, 8);
  return in.gcount() == 8 && std::memcmp(signature, "\x89HDF\r\n\x1a\n", 8) == 0;
}

// Frames of H5MD trajectories (one run, or the segments of one run written by
// `powderflow run --restart A -o B`) or of LIGGGHTS dump files, in time order;
// a frame whose step does not follow the previous one (the first frame of a
// checkpoint-only file repeats a frame of the segment it was taken from) is skipped.
class Trajectory {
 public:
  Trajectory(const std::vector<std::string>& paths, const io::LiggghtsDumpOptions& dump_options)
      : dump_options_(dump_options) {
    if (paths.empty()) throw std::runtime_error("no trajectory given");
    std::size_t n_hdf5 = 0;
    for (const auto& p : paths) n_hdf5 += is_hdf5(p);
    if (n_hdf5 > 0) {
      if (n_hdf5 != paths.size())
        throw std::runtime_error("give H5MD trajectories only, or LIGGGHTS dump files only");
      format_ = "h5md";
      for (const auto& p : paths) segments_.push_back(std::make_unique<io::H5mdReader>(p));
      std::stable_sort(segments_.begin(), segments_.end(), [](const auto& a, const auto& b) {
        return first_step(*a) < first_step(*b);
      });
      for (std::size_t k = 1; k < segments_.size(); ++k) check_continues(*segments_[k - 1], *segments_[k]);
      return;
    }
    format_ = "liggghts-dump";
    std::vector<std::pair<std::int64_t, std::string>> ordered;
    for (const auto& p : paths) ordered.emplace_back(io::first_liggghts_timestep(p), p);
    std::stable_sort(ordered.begin(), ordered.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    for (auto& [step, p] : ordered) dumps_.push_back(p);
  }

  const std::string& format() const { return format_; }
  // Segments of one run all carry the run's steady-state time once reached.
  std::optional<double> recorded_steady_time() const {
    for (const auto& r : segments_) {
      if (const auto t = r->steady_state_time()) return t;
    }
    return std::nullopt;
  }

  // f(index, frame, fallen) for every frame (wanted == nullptr) or the wanted
  // ones; the frame without the particles that fell out of the chute, and
  // how many those were (analysis::drop_fallen). Warnings (dropped frames) go
  // to `warn` once per call.
  void for_each(const std::function<void(std::size_t, const io::Frame&, std::size_t)>& f,
                const std::vector<char>* wanted, const std::function<void(const std::string&)>& warn) const {
    std::size_t index = 0;
    std::int64_t last_step = -1;
    const auto visit = [&](io::Frame&& frame) {
      if (index > 0 && frame.step <= last_step) return false;
      last_step = frame.step;
      if (!wanted || (index < wanted->size() && (*wanted)[index])) {
        const std::size_t fallen = analysis::drop_fallen(frame);
        f(index, frame, fallen);
      }
      ++index;
      return true;
    };
    for (std::size_t s = 0; s < segments_.size(); ++s) {
      const io::H5mdReader& r = *segments_[s];
      for (std::size_t k = 0; k < r.num_frames(); ++k) {
        // Only the frames of a segment are read that follow the previous segment.
        if (index > 0 && r.steps()[k] <= last_step) continue;
        const bool needed = !wanted || (index < wanted->size() && (*wanted)[index]);
        if (needed) {
          visit(r.read_frame(k));
        } else {
          last_step = r.steps()[k];
          ++index;
        }
      }
    }
    io::Frame frame;
    for (const auto& path : dumps_) {
      io::LiggghtsDumpReader reader(path, dump_options_);
      while (reader.next(frame)) {
        if (!visit(io::Frame(frame))) {
          warn(path + ": timestep " + std::to_string(frame.step) + " does not follow " +
               std::to_string(last_step) + "; frame skipped");
        }
      }
      if (!reader.truncation_warning().empty()) warn(reader.truncation_warning());
    }
  }

  // Drain-plane crossings so far (frozen or re-inserted) through every
  // segment, if every one records them (format 1.1 on); none from dumps.
  std::optional<io::TimeSeries> drain_crossings() const {
    if (segments_.empty()) return std::nullopt;
    io::TimeSeries all;
    for (const auto& r : segments_) {
      const auto s = r->drain_crossings();
      if (!s) return std::nullopt;
      for (std::size_t k = 0; k < s->step.size(); ++k) {
        if (!all.step.empty() && s->step[k] <= all.step.back()) continue;
        all.step.push_back(s->step[k]);
        all.time.push_back(s->time[k]);
        all.value.push_back(s->value[k]);
      }
    }
    return all;
  }

 private:
  static std::int64_t first_step(const io::H5mdReader& r) {
    return r.num_frames() > 0 ? r.steps().front() : std::numeric_limits<std::int64_t>::max();
  }
  // A later segment must hold the same particles and start no later than one
  // frame interval after the end of the earlier one (no gap in time).
  static void check_continues(const io::H5mdReader& a, const io::H5mdReader& b) {
    if (a.ids() != b.ids() || a.species() != b.species()) {
      throw std::runtime_error(b.path() + ": holds other particles than " + a.path() +
                               " (not a segment of the same run)");
    }
    if (a.num_frames() == 0 || b.num_frames() == 0) return;
    std::int64_t interval = 0;
    for (const io::H5mdReader* r : {&a, &b}) {
      if (r->num_frames() > 1) interval = std::max(interval, r->steps()[1] - r->steps()[0]);
    }
    if (b.steps().front() > a.steps().back() + interval) {
      std::ostringstream msg;
      msg << b.path() << ": starts at step " << b.steps().front() << " (t = " << b.times().front()
          << " tau), after a gap from the end of " << a.path() << " (step " << a.steps().back()
          << ", t = " << a.times().back() << " tau; frames every " << interval
          << " steps): give every segment of the run";
      throw std::runtime_error(msg.str());
    }
  }

  io::LiggghtsDumpOptions dump_options_;
  std::vector<std::unique_ptr<io::H5mdReader>> segments_;
  std::vector<std::string> dumps_;
  std::string format_;
};

struct KineticEnergy {
  double translational = 0, rotational = 0;
};

// Mobile particles only; rotation of solid spheres, I = 2/5 m r^2.
KineticEnergy kinetic_energy(const io::Frame& frame) {
  const auto& p = frame.particles;
  KineticEnergy ke;
  for (std::size_t k = 0; k < p.size(); ++k) {
    if (p.species[k] == io::kBed) continue;
    ke.translational += 0.5 * p.mass[k] * (p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k] + p.vz[k] * p.vz[k]);
    ke.rotational += 0.2 * p.mass[k] * p.radius[k] * p.radius[k] *
                     (p.wx[k] * p.wx[k] + p.wy[k] * p.wy[k] + p.wz[k] * p.wz[k]);
  }
  return ke;
}

// Distributions whose keys appear over time (earlier instants count as zero).
class Distribution {
 public:
  using Key = std::tuple<int, int, int>;
  void add(const std::map<Key, double>& values) {
    for (auto& [key, avg] : averages_) {
      if (!values.count(key)) avg.add(0.0);
    }
    for (const auto& [key, v] : values) {
      auto [it, inserted] = averages_.try_emplace(key);
      if (inserted) {
        for (std::int64_t k = 0; k < instants_; ++k) it->second.add(0.0);
      }
      it->second.add(v);
    }
    ++instants_;
  }
  const std::map<Key, BlockAverager>& averages() const { return averages_; }

 private:
  std::map<Key, BlockAverager> averages_;
  std::int64_t instants_ = 0;
};

std::ofstream open_csv(const fs::path& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path.string() + ": cannot write");
  out << std::setprecision(10);
  return out;
}

struct Settings {
  std::vector<std::string> inputs;
  std::string out_dir;
  bool force = false;  // replace the results of an earlier analysis
  io::LiggghtsDumpOptions dump;
  std::optional<double> from;
  std::optional<double> to;  // end of the averaging window (inclusive); unset: the last frame
  bool all = false;
  std::size_t instants = 0;
  analysis::SteadyStateParams steady;
  double bin_width = 0.1;
  std::optional<double> z_min, z_max;
  bool write_pairs = false;
  analysis::ContactParams contacts;
  analysis::CoverageParams coverage;
  analysis::FlowParams flow;
  std::optional<std::string> reference;
};

std::vector<double> parse_list(const std::string& text, const std::string& option) {
  std::vector<double> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    try {
      std::size_t used = 0;
      out.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw std::runtime_error("--" + option + ": '" + item +
                               "' is not a number (expected e.g. 0,1e-4,1e-3,1e-2)");
    }
  }
  return out;
}

int run(const Settings& s) {
  const Trajectory traj(s.inputs, s.dump);
  const fs::path out(s.out_dir);
  {
    std::vector<fs::path> outputs;
    for (const char* name : {"summary.json", "instants.csv", "kinetic_energy.csv", "contacts.csv", "coverage_series.csv",
                             "coverage_particles.csv", "flow_series.csv", "profiles.csv",
                             "coverage_histogram.csv", "coordination.csv", "contacts"}) {
      outputs.push_back(out / name);
    }
    refuse_existing(outputs, s.force);
  }
  fs::create_directories(s.out_dir);
  const auto warn = [](const std::string& w) { std::cerr << "powderflow analyze: warning: " << w << "\n"; };

  // Pass 1: kinetic energy of every frame, and the height range.
  std::vector<double> times;
  std::vector<std::int64_t> steps;
  std::vector<KineticEnergy> ke;
  double z_lo = INFINITY, z_hi = -INFINITY;
  traj.for_each(
      [&](std::size_t, const io::Frame& f, std::size_t) {
        times.push_back(f.time);
        steps.push_back(f.step);
        ke.push_back(kinetic_energy(f));
        for (std::size_t k = 0; k < f.particles.size(); ++k) {
          z_lo = std::min(z_lo, f.particles.z[k] - f.particles.radius[k]);
          z_hi = std::max(z_hi, f.particles.z[k] + f.particles.radius[k]);
        }
      },
      nullptr, warn);
  if (times.empty()) throw std::runtime_error("the trajectory holds no complete frame");

  // The averaging window.
  io::Json window;
  std::size_t first = 0;
  if (s.all) {
    window["source"] = "--all";
  } else if (s.from) {
    window["source"] = "--from";
    first = static_cast<std::size_t>(std::lower_bound(times.begin(), times.end(), *s.from) - times.begin());
  } else if (const auto t_s = traj.recorded_steady_time()) {
    window["source"] = "recorded steady-state time";
    first = static_cast<std::size_t>(std::lower_bound(times.begin(), times.end(), *t_s) - times.begin());
  } else {
    std::vector<double> translational;
    for (const auto& e : ke) translational.push_back(e.translational);
    const auto steady = analysis::detect_steady_state(times, translational, s.steady);
    if (!steady.found) {
      std::ostringstream msg;
      msg << "no steady state: the translational kinetic energy "
          << (s.steady.blocks == 1 ? "never stays" : "never has " + std::to_string(s.steady.blocks) + " span means")
          << " within " << 100 * s.steady.tolerance << " % of its mean over " << s.steady.window
          << " tau (frames at t = " << times.front() << " .. " << times.back()
          << " tau). Pass --from T or --all, or change --steady-window/--steady-tolerance/--steady-blocks";
      throw std::runtime_error(msg.str());
    }
    window["source"] = "detected (kinetic energy)";
    first = steady.first;
  }
  const std::size_t last =
      s.to ? static_cast<std::size_t>(std::upper_bound(times.begin(), times.end(), *s.to) - times.begin())
           : times.size();
  if (first >= last)
    throw std::runtime_error("the averaging window holds no frame (--from beyond the end, or --to before the start?)");
  if (s.to) window["to_option"] = *s.to;
  const auto instants = analysis::select_instants(first, last - first, s.instants);
  std::vector<char> wanted(times.size(), 0);
  for (const auto k : instants) wanted[k] = 1;
  const double interval = instants.size() > 1 ? (times[instants.back()] - times[instants.front()]) /
                                                    static_cast<double>(instants.size() - 1)
                                              : 0.0;
  window["from_time"] = times[first];
  window["to_time"] = times[last - 1];
  window["frames_in_window"] = last - first;
  window["steady_window_tau"] = s.steady.window;
  window["steady_tolerance"] = s.steady.tolerance;
  window["steady_blocks"] = s.steady.blocks;

  {
    auto csv = open_csv(out / "kinetic_energy.csv");
    csv << "frame,step,time,ke_translational,ke_rotational,in_window,analyzed\n";
    for (std::size_t k = 0; k < times.size(); ++k) {
      csv << k << "," << steps[k] << "," << times[k] << "," << ke[k].translational << "," << ke[k].rotational
          << "," << (k >= first && k < last) << "," << static_cast<int>(wanted[k]) << "\n";
    }
  }

  const double grid_lo = s.z_min.value_or(std::floor(z_lo / s.bin_width) * s.bin_width);
  const double grid_hi = s.z_max.value_or(std::ceil(z_hi / s.bin_width) * s.bin_width);
  if ((grid_hi - grid_lo) / s.bin_width > 1e6) {
    std::ostringstream msg;
    msg << "profile range " << grid_lo << " .. " << grid_hi << " d_p needs over a million bins of "
        << s.bin_width << " (a particle far from the layer?): set --zmin/--zmax or --bin-width";
    throw std::runtime_error(msg.str());
  }
  const auto grid = analysis::make_slab_grid(grid_lo, grid_hi, s.bin_width);
  const auto n_bins = static_cast<std::size_t>(grid.n_bins);
  const std::vector<std::string> profile_columns = {"phi_bulk",     "phi_lubricant", "phi_bed",
                                                    "phi_mobile",   "vx_bulk",       "T_bulk",
                                                    "vx_lubricant", "T_lubricant"};
  std::vector<std::vector<BlockAverager>> profile(profile_columns.size(), std::vector<BlockAverager>(n_bins));

  // Pass 2: the instants.
  const auto crossings = traj.drain_crossings();
  // The count at a frame: its last sample at or before the frame's step.
  const auto crossings_at = [&crossings](std::int64_t step) {
    const auto after = std::upper_bound(crossings->step.begin(), crossings->step.end(), step);
    return after == crossings->step.begin()
               ? NAN
               : crossings->value[static_cast<std::size_t>(after - crossings->step.begin() - 1)];
  };
  InstantTable table;
  Distribution coordination;
  std::vector<BlockAverager> histogram(static_cast<std::size_t>(s.coverage.histogram_bins));
  auto contacts_csv = open_csv(out / "contacts.csv");
  contacts_csv << "time,step";
  for (const auto& [a, b] : species_pairs()) contacts_csv << ",n_" << pair_key(a, b);
  for (const double eps : s.contacts.gap_tolerances) {
    for (const auto& [a, b] : species_pairs()) contacts_csv << ",n_" << pair_key(a, b) << "_gap_lt_" << eps_text(eps);
  }
  contacts_csv << "\n";
  auto coverage_csv = open_csv(out / "coverage_series.csv");
  coverage_csv << "time,mean,std,fraction_above_0.5,fraction_above_0.9,free_lubricant,fallbacks\n";
  auto particles_csv = open_csv(out / "coverage_particles.csv");
  particles_csv << "time,id,coverage,n_caps\n";
  auto flow_csv = open_csv(out / "flow_series.csv");
  flow_csv << "time,flow_rate_bulk,thickness,free_surface,layer_bottom,base,phi_reference,surface_velocity\n";
  if (s.write_pairs) fs::create_directories(out / "contacts");
  double length_x = 0, length_y = 0;

  traj.for_each(
      [&](std::size_t k, const io::Frame& f, std::size_t fallen) {
        const auto& p = f.particles;
        length_x = f.box.length(0);
        length_y = f.box.length(1);
        const auto contacts = analysis::compute_contacts(f, s.contacts);
        const auto coverage = analysis::compute_coverage(f, contacts, s.coverage);
        const auto packing = analysis::compute_packing(f, grid);
        const auto velocity = analysis::compute_velocity_profile(f, grid);
        const auto flow =
            analysis::compute_flow(packing, velocity, analysis::bed_top(f), f.box.length(1), s.flow);

        std::vector<std::pair<std::string, double>> row;
        const auto put = [&row](std::string key, double v) { row.emplace_back(std::move(key), v); };
        put("ke_translational", ke[k].translational);
        put("ke_rotational", ke[k].rotational);
        put("fallen", static_cast<double>(fallen));
        if (crossings) put("drain_crossings", crossings_at(f.step));
        contacts_csv << f.time << "," << f.step;
        for (const auto& [a, b] : species_pairs()) {
          put("n_" + pair_key(a, b), static_cast<double>(contacts.n(a, b)));
          contacts_csv << "," << contacts.n(a, b);
        }
        for (std::size_t e = 0; e < s.contacts.gap_tolerances.size(); ++e) {
          for (const auto& [a, b] : species_pairs()) {
            const auto n = contacts.count_within[e][static_cast<std::size_t>(a)][static_cast<std::size_t>(b)];
            put("n_" + pair_key(a, b) + "_gap_lt_" + eps_text(s.contacts.gap_tolerances[e]),
                    static_cast<double>(n));
            contacts_csv << "," << n;
          }
        }
        contacts_csv << "\n";

        // Coordination: mean per species and partner, and the distribution.
        std::array<std::int64_t, io::kNumSpecies> count{};
        std::map<Distribution::Key, double> dist;
        std::array<std::array<double, io::kNumSpecies + 1>, io::kNumSpecies> sum{};
        for (std::size_t i = 0; i < p.size(); ++i) {
          const int sp = p.species[i];
          ++count[static_cast<std::size_t>(sp)];
          int all = 0;
          for (int q = 0; q < io::kNumSpecies; ++q) {
            const int z = contacts.coordination[i][static_cast<std::size_t>(q)];
            all += z;
            sum[static_cast<std::size_t>(sp)][static_cast<std::size_t>(q)] += z;
            dist[{sp, q, z}] += 1;
          }
          sum[static_cast<std::size_t>(sp)][io::kNumSpecies] += all;
          dist[{sp, io::kNumSpecies, all}] += 1;
        }
        for (auto& [key, v] : dist)
          v /= static_cast<double>(count[static_cast<std::size_t>(std::get<0>(key))]);
        coordination.add(dist);
        for (int sp = 0; sp < io::kNumSpecies; ++sp) {
          if (count[static_cast<std::size_t>(sp)] == 0) continue;
          for (int q = 0; q <= io::kNumSpecies; ++q) {
            const std::string partner =
                q < io::kNumSpecies ? io::kSpeciesNames[static_cast<std::size_t>(q)] : "all";
            put("z_" + io::kSpeciesNames[static_cast<std::size_t>(sp)] + "_" + partner,
                    sum[static_cast<std::size_t>(sp)][static_cast<std::size_t>(q)] /
                        static_cast<double>(count[static_cast<std::size_t>(sp)]));
          }
        }

        put("coverage_mean", coverage.mean);
        put("coverage_std", coverage.std);
        put("coverage_above_0.5", coverage.fraction_above_half);
        put("coverage_above_0.9", coverage.fraction_above_90);
        put("free_lubricant", static_cast<double>(coverage.free_lubricant));
        put("coverage_fallbacks", static_cast<double>(coverage.fallbacks));
        for (std::size_t b = 0; b < histogram.size(); ++b) histogram[b].add(coverage.histogram[b]);
        coverage_csv << f.time << "," << coverage.mean << "," << coverage.std << ","
                     << coverage.fraction_above_half << "," << coverage.fraction_above_90 << ","
                     << coverage.free_lubricant << "," << coverage.fallbacks << "\n";
        for (std::size_t m = 0; m < coverage.particle.size(); ++m) {
          particles_csv << f.time << "," << p.id[static_cast<std::size_t>(coverage.particle[m])] << ","
                        << coverage.coverage[m] << "," << coverage.n_caps[m] << "\n";
        }

        put("flow_rate_bulk", flow.flow_rate);
        put("flow_rate_layer", flow.layer_flow_rate);
        put("thickness", flow.thickness);
        put("free_surface", flow.free_surface);
        put("layer_bottom", flow.layer_bottom);
        put("base", flow.base);
        put("phi_reference", flow.phi_reference);
        put("surface_velocity", flow.surface_velocity);
        if (std::isfinite(flow.slip_velocity)) put("slip_velocity", flow.slip_velocity);
        double bulk_mass = 0, bulk_momentum = 0;
        for (std::size_t i = 0; i < p.size(); ++i) {
          if (p.species[i] != io::kBulk) continue;
          bulk_mass += p.mass[i];
          bulk_momentum += p.mass[i] * p.vx[i];
        }
        if (bulk_mass > 0) put("mean_velocity_bulk", bulk_momentum / bulk_mass);
        // Mean centre height per mobile species: lubricant moving up or down
        // through the bulk (segregation) shows here first.
        for (const int sp : {io::kBulk, io::kLubricant}) {
          double sum_z = 0;
          std::size_t count = 0;
          for (std::size_t i = 0; i < p.size(); ++i) {
            if (p.species[i] != sp) continue;
            sum_z += p.z[i];
            ++count;
          }
          if (count > 0)
            put("height_" + io::kSpeciesNames[static_cast<std::size_t>(sp)],
                sum_z / static_cast<double>(count));
        }
        table.add_row(f.time, f.step, row);
        flow_csv << f.time << "," << flow.flow_rate << "," << flow.thickness << "," << flow.free_surface
                 << "," << flow.layer_bottom << "," << flow.base << "," << flow.phi_reference << ","
                 << flow.surface_velocity << "\n";

        const std::vector<const std::vector<double>*> columns = {
            &packing.phi[io::kBulk],      &packing.phi[io::kLubricant],
            &packing.phi[io::kBed],       &packing.phi_mobile,
            &velocity.vx[io::kBulk],      &velocity.temperature[io::kBulk],
            &velocity.vx[io::kLubricant], &velocity.temperature[io::kLubricant]};
        for (std::size_t c = 0; c < columns.size(); ++c) {
          for (std::size_t b = 0; b < n_bins; ++b) {
            const double v = (*columns[c])[b];
            if (!std::isnan(v)) profile[c][b].add(v);  // empty bins: no velocity at this instant
          }
        }

        if (s.write_pairs) {
          auto pairs_csv = open_csv(out / "contacts" / ("contacts_" + std::to_string(f.step) + ".csv"));
          pairs_csv << "id_i,id_j,species_i,species_j,gap,overlap\n";
          const auto& pl = contacts.pairs;
          for (std::size_t m = 0; m < pl.size(); ++m) {
            const auto i = static_cast<std::size_t>(pl.i[m]), j = static_cast<std::size_t>(pl.j[m]);
            pairs_csv << p.id[i] << "," << p.id[j] << ","
                      << io::kSpeciesNames[static_cast<std::size_t>(p.species[i])] << ","
                      << io::kSpeciesNames[static_cast<std::size_t>(p.species[j])] << "," << pl.gap[m] << ","
                      << (pl.gap[m] < 0) << "\n";
          }
        }
      },
      &wanted, [](const std::string&) {});  // pass 1 reported the warnings

  // Time-averaged outputs.
  {
    auto csv = open_csv(out / "profiles.csv");
    csv << "z_lo,z_hi,z";
    for (const auto& c : profile_columns) csv << "," << c << "," << c << "_err," << c << "_n";
    csv << "\n";
    for (std::size_t b = 0; b < n_bins; ++b) {
      csv << grid.lower(static_cast<int>(b)) << "," << grid.lower(static_cast<int>(b) + 1) << ","
          << grid.centre(static_cast<int>(b));
      for (std::size_t c = 0; c < profile_columns.size(); ++c) {
        const auto e = profile[c][b].estimate();
        if (e.n == 0) {
          csv << ",,,0";
        } else {
          csv << "," << e.mean << ",";
          if (e.n > 1) csv << e.std_error;
          csv << "," << e.n;
        }
      }
      csv << "\n";
    }
  }
  {
    auto csv = open_csv(out / "coverage_histogram.csv");
    csv << "coverage_lo,coverage_hi,fraction,fraction_err\n";
    for (std::size_t b = 0; b < histogram.size(); ++b) {
      const auto e = histogram[b].estimate();
      csv << static_cast<double>(b) / histogram.size() << "," << static_cast<double>(b + 1) / histogram.size()
          << "," << e.mean << "," << e.std_error << "\n";
    }
  }
  {
    auto csv = open_csv(out / "coordination.csv");
    csv << "species,partner,k,fraction,fraction_err\n";
    for (const auto& [key, avg] : coordination.averages()) {
      const auto [sp, q, z] = key;
      const auto e = avg.estimate();
      csv << io::kSpeciesNames[static_cast<std::size_t>(sp)] << ","
          << (q < io::kNumSpecies ? io::kSpeciesNames[static_cast<std::size_t>(q)] : std::string("all"))
          << "," << z << "," << e.mean << "," << e.std_error << "\n";
    }
  }

  io::Json summary;
  summary["tool"] = "powderflow analyze";
  summary["format"] = traj.format();
  for (const auto& in : s.inputs) summary["inputs"].push_back(in);
  summary["frames_total"] = times.size();
  summary["window"] = window;
  summary["instants"] = instants.size();
  summary["instant_interval_tau"] = interval;
  summary["first_instant_time"] = times[instants.front()];
  summary["last_instant_time"] = times[instants.back()];
  io::Json& settings = summary["settings"];
  settings["bin_width"] = s.bin_width;
  settings["z_range"].push_back(grid.z_lo);
  settings["z_range"].push_back(grid.z_hi());
  for (const double eps : s.contacts.gap_tolerances) settings["gap_tolerances"].push_back(eps);
  settings["coverage_method"] = s.coverage.method == analysis::CoverageMethod::kExact ? "exact" : "sampled";
  settings["coverage_contact_tolerance"] = s.coverage.contact_tolerance;
  settings["flow_velocity_fraction"] = s.flow.velocity_fraction;
  settings["surface_fraction"] = s.flow.surface_fraction;
  settings["box_length_x"] = length_x;
  settings["box_length_y"] = length_y;
  add_summary_estimates(summary, table, s.contacts.gap_tolerances, s.reference);
  table.write_csv(out / "instants.csv");
  std::ofstream(out / "summary.json") << summary.dump();

  const auto q = table.estimate("flow_rate_bulk");
  std::cout << "analyzed " << instants.size() << " of " << times.size()
            << " frames (t = " << times[instants.front()] << " .. " << times[instants.back()]
            << " tau, window: " << window.find("source")->as_string() << ")\n"
            << "  Q_p = " << q.mean << " +- " << q.std_error
            << " d_p^3/tau (layer read as solid: " << table.estimate("flow_rate_layer").mean << ")\n"
            << "  n_pp = " << table.estimate("n_pp").mean << ", n_pl = " << table.estimate("n_pl").mean
            << ", n_ll = " << table.estimate("n_ll").mean << "\n"
            << "  coverage = " << table.estimate("coverage_mean").mean << " +- "
            << table.estimate("coverage_mean").std_error << "\n";
  if (const io::Json* a = summary["flow"].find("acceleration_bulk")) {
    std::cout << "  bulk acceleration = " << a->find("slope")->as_number() << " +- "
              << a->find("std_error")->as_number() << " d_p/tau^2";
    if (const io::Json* slip = summary["flow"].find("slip_fraction")) {
      std::cout << ", slip at the bed = " << slip->as_number() << " of the surface velocity";
    }
    std::cout << "\n";
  }
  std::cout << "  results in " << out.string() << "\n";
  return 0;
}

}  // namespace

int cmd_analyze(const Args& args) {
  Settings s;
  std::string species_map, gap_list = "0,1e-4,1e-3,1e-2", coverage_method = "exact";
  double from = 0, heaviness = 2.4, z_min = 0, z_max = 0;
  po::options_description opts("powderflow analyze TRAJECTORY... --out DIR");
  opts.add_options()("help,h", "this help")("trajectory", po::value(&s.inputs)->multitoken(),
                                            "H5MD trajectory (or the segment files of one run), or LIGGGHTS dump custom files (.gz ok)")(
      "out,o", po::value(&s.out_dir)->required(), "output folder (CSV files and summary.json)")(
      "from", po::value(&from), "average from time T (tau) instead of the steady-state start")(
      "all", po::bool_switch(&s.all), "average over every frame")(
      "to", po::value<double>(), "end the averaging window at time T (tau; default: the last frame)")(
      "instants", po::value(&s.instants)->default_value(0),
      "N instants spread uniformly over the window (0: every frame)")(
      "steady-window", po::value(&s.steady.window)->default_value(5.0), "steady-state window, tau")(
      "steady-tolerance", po::value(&s.steady.tolerance)->default_value(0.01, "0.01"),
      "relative kinetic-energy band")(
      "steady-blocks", po::value(&s.steady.blocks)->default_value(5),
      "spans of the window whose means must lie in the band (1: every frame)")("bin-width", po::value(&s.bin_width)->default_value(0.1, "0.1"),
                                      "profile bin width, d_p")(
      "zmin", po::value(&z_min), "lower edge of the profile bins, d_p (default: lowest particle bottom)")(
      "zmax", po::value(&z_max), "upper edge of the profile bins, d_p (default: highest particle top)")(
      "gap-tolerances", po::value(&gap_list),
      "eps list for contact counts n(eps), gap < eps min(r) (default 0,1e-4,1e-3,1e-2)")(
      "force", po::bool_switch(&s.force), "overwrite the results of an earlier analysis in --out")(
      "plots", "also write charts (PNG + SVG) of the profiles, coverage histogram, contacts and energy")(
      "contacts", po::bool_switch(&s.write_pairs),
      "write the pair list of every instant (contacts/contacts_STEP.csv)")(
      "coverage-method", po::value(&coverage_method), "exact (Gauss-Bonnet, default) or sampled")(
      "coverage-samples", po::value(&s.coverage.samples)->default_value(16384),
      "points of the sampled coverage")(
      "coverage-tolerance", po::value(&s.coverage.contact_tolerance)->default_value(0.0),
      "lubricant coats if gap < this * r_lubricant (<= largest gap tolerance)")(
      "flow-threshold", po::value(&s.flow.velocity_fraction)->default_value(0.05, "0.05"),
      "layer bottom where v_x reaches this fraction of the surface velocity")(
      "reference", po::value<std::string>(), "reference run (folder or summary.json) for Q_p / Q_p0")(
      "species-map", po::value(&species_map),
      "LIGGGHTS types, e.g. 1=bed,2=bulk,3=lubricant (default: by radius)")(
      "bulk-min-radius", po::value(&s.dump.bulk_min_radius)->default_value(0.25),
      "LIGGGHTS dumps without --species-map: radius >= this is bulk/bed, d_p")(
      "dt", po::value(&s.dump.time_step)->default_value(1e-5, "1e-5"),
      "LIGGGHTS time step, tau (frame time = step * dt)")(
      "heaviness", po::value(&heaviness)->default_value(2.4, "2.4"),
      "LIGGGHTS dumps without mass column: bulk/lubricant density ratio");
  const auto parsed = parse_options(args, opts, "trajectory", -1, "Definitions of every quantity: docs/analysis.md\n");
  if (!parsed) return 0;
  const po::variables_map& vm = *parsed;
  if (s.inputs.empty()) throw std::runtime_error("no trajectory given (see --help)");
  if (vm.count("from")) s.from = from;
  if (vm.count("to")) s.to = vm["to"].as<double>();
  if (s.all && s.from) throw std::runtime_error("--all and --from exclude each other");
  if (vm.count("zmin")) s.z_min = z_min;
  if (vm.count("zmax")) s.z_max = z_max;
  if (vm.count("reference")) s.reference = vm["reference"].as<std::string>();
  s.contacts.gap_tolerances = parse_list(gap_list, "gap-tolerances");
  if (coverage_method == "sampled") {
    s.coverage.method = analysis::CoverageMethod::kSampled;
  } else if (coverage_method != "exact") {
    throw std::runtime_error("--coverage-method: '" + coverage_method + "' (expected exact or sampled)");
  }
  if (!species_map.empty()) s.dump.species_of_type = io::parse_species_map(species_map);
  if (!(heaviness > 0)) throw std::runtime_error("--heaviness must be > 0");
  s.dump.lubricant_density = s.dump.bulk_density / heaviness;
  if (!(s.dump.time_step > 0)) throw std::runtime_error("--dt must be > 0");
  const int status = run(s);
  if (status == 0 && vm.count("plots")) {
    for (const auto& path : write_analysis_plots(s.out_dir)) std::cout << "  chart " << path.string() << "\n";
  }
  return status;
}

}  // namespace powderflow::apps
