// powderflow merge: one analysis of a run from the analyses of its segments
// (`powderflow run --restart A -o B` pieces, analysed where each was run), so a
// run carried across machines or sessions is averaged over its whole window
// without its trajectories. Scalars (summary.json) are recomputed from the
// concatenated per-instant tables: the same means and block-averaging errors
// as one analysis of all frames. Profiles, the coverage histogram and the
// coordination distribution are averages weighted by instants, with errors
// combined as if the segments were independent (docs/analysis.md §Segments).
// --from/--to narrow the window afterwards (a flow that relaxes long after its
// kinetic energy is steady): scalars and per-instant series exactly; profiles,
// histogram and coordination only from the segments wholly inside.
#include <boost/program_options.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <tuple>

#include "apps/analysis_summary.h"
#include "apps/command_line.h"
#include "apps/commands.h"
#include "apps/output_guard.h"
#include "io/json.h"

namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace powderflow::apps {
namespace {

// The per-instant CSVs, concatenated in time order.
const char* const kSeriesFiles[] = {"contacts.csv", "coverage_series.csv", "flow_series.csv",
                                    "coverage_particles.csv"};

struct Segment {
  fs::path dir;
  io::Json summary;
  InstantTable instants;
  Csv kinetic_energy;
};

io::Json read_json(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot read (not an analysis folder?)");
  std::stringstream text;
  text << in.rdbuf();
  return io::Json::parse(text.str(), path.string());
}

Segment read_segment(const fs::path& dir) {
  Segment s{dir, read_json(dir / "summary.json"), {}, {}};
  if (!fs::exists(dir / "instants.csv")) {
    throw std::runtime_error(
        (dir / "instants.csv").string() +
        ": missing (analysed by a powderflow older than merge? analyse the segment again)");
  }
  s.instants = InstantTable::from_csv(read_csv(dir / "instants.csv"));
  if (s.instants.time.empty()) throw std::runtime_error((dir / "instants.csv").string() + ": no instant");
  s.kinetic_energy = read_csv(dir / "kinetic_energy.csv");
  return s;
}

// Settings that must agree for the segments to be one analysis (z_range may differ).
std::string settings_key(const io::Json& summary, const std::string& name) {
  const io::Json* settings = summary.find("settings");
  const io::Json* v = settings ? settings->find(name) : nullptr;
  return v ? v->dump(0) : "(absent)";
}

void check_same_settings(const Segment& a, const Segment& b) {
  for (const char* key : {"bin_width", "gap_tolerances", "coverage_method", "coverage_contact_tolerance",
                          "flow_velocity_fraction", "surface_fraction", "box_length_x", "box_length_y"}) {
    if (settings_key(a.summary, key) != settings_key(b.summary, key)) {
      throw std::runtime_error((b.dir / "summary.json").string() + ": settings." + key + " = " +
                               settings_key(b.summary, key) + ", but " + settings_key(a.summary, key) +
                               " in " + (a.dir / "summary.json").string() +
                               " (analyse every segment with the same options)");
    }
  }
}

// b must start after a's last instant (no instant twice) and without a gap in
// the frames (kinetic_energy.csv lists every frame of a segment).
void check_continues(const Segment& a, const Segment& b) {
  if (b.instants.step.front() <= a.instants.step.back()) {
    std::ostringstream msg;
    msg << b.dir.string() << ": its first instant (step " << b.instants.step.front()
        << ") is not after the last of " << a.dir.string() << " (step " << a.instants.step.back()
        << "): the analyses overlap; analyse each segment file on its own";
    throw std::runtime_error(msg.str());
  }
  const auto a_steps = a.kinetic_energy.column("step"), b_steps = b.kinetic_energy.column("step");
  double interval = 0;
  for (const auto* s : {&a_steps, &b_steps}) {
    if (s->size() > 1) interval = std::max(interval, (*s)[1] - (*s)[0]);
  }
  if (b_steps.front() > a_steps.back() + interval) {
    std::ostringstream msg;
    msg << b.dir.string() << ": its frames start at step " << b_steps.front()
        << ", after a gap from the end of " << a.dir.string() << " (step " << a_steps.back()
        << "): merge every segment of the run";
    throw std::runtime_error(msg.str());
  }
}

std::ofstream open_out(const fs::path& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path.string() + ": cannot write");
  out << std::setprecision(10);
  return out;
}

// Times [from, to] (tau) of the merged window.
struct TimeRange {
  double from = -INFINITY, to = INFINITY;
  bool contains(double t) const { return t >= from && t <= to; }
  bool narrowed() const { return std::isfinite(from) || std::isfinite(to); }
};

// Lines of segment CSVs in time order: each segment adds its rows after the
// last time already written (a frame repeated by a checkpoint-only file once),
// within `range`.
std::int64_t concatenate_series(const std::vector<Segment>& segments, const std::string& name,
                                const fs::path& out_dir, bool renumber_frames, const TimeRange& range = {}) {
  std::string header;
  std::ofstream out;
  double last_time = -INFINITY;
  std::int64_t frame = 0;
  for (const auto& seg : segments) {
    const Csv csv = read_csv(seg.dir / name);
    std::ostringstream h;
    for (std::size_t c = 0; c < csv.header.size(); ++c) h << (c ? "," : "") << csv.header[c];
    if (header.empty()) {
      header = h.str();
      out = open_out(out_dir / name);
      out << header << "\n";
    } else if (h.str() != header) {
      throw std::runtime_error((seg.dir / name).string() + ": columns differ from the first segment's");
    }
    const std::size_t time_col = csv.index("time");
    double segment_last = last_time;
    for (std::size_t r = 0; r < csv.rows.size(); ++r) {
      const double t = csv.number(r, time_col);
      if (!(t > last_time)) continue;
      segment_last = std::max(segment_last, t);
      if (!range.contains(t)) continue;
      const auto& cells = csv.rows[r];
      for (std::size_t c = 0; c < cells.size(); ++c) {
        if (c) out << ",";
        out << (renumber_frames && c == 0 ? std::to_string(frame) : cells[c]);
      }
      out << "\n";
      ++frame;
    }
    last_time = segment_last;
  }
  return frame;
}

// Weighted mean and independent-segment error of one cell.
struct Pooled {
  double weight = 0, sum = 0, err2 = 0;
  void add(double w, double mean, double err) {
    if (!(w > 0) || std::isnan(mean)) return;
    weight += w;
    sum += w * mean;
    if (std::isfinite(err)) err2 += w * w * err * err;
  }
  double mean() const { return weight > 0 ? sum / weight : NAN; }
  double error() const { return weight > 0 ? std::sqrt(err2) / weight : NAN; }
};

void write_cell(std::ostream& out, double v) {
  out << ",";
  if (std::isfinite(v)) out << v;
}

void merge_profiles(const std::vector<Segment>& segments, double bin_width, const fs::path& out_dir) {
  std::vector<std::string> columns;  // value columns (with _err and _n twins)
  std::map<long long, std::map<std::string, Pooled>> bins;
  for (const auto& seg : segments) {
    const Csv csv = read_csv(seg.dir / "profiles.csv");
    if (columns.empty()) {
      for (std::size_t c = 3; c + 2 < csv.header.size(); c += 3) columns.push_back(csv.header[c]);
    }
    const std::size_t lo = csv.index("z_lo");
    for (std::size_t r = 0; r < csv.rows.size(); ++r) {
      const long long key = std::llround(csv.number(r, lo) / bin_width);
      auto& bin = bins[key];
      for (const auto& c : columns) {
        const double n = csv.number(r, csv.index(c + "_n"));
        bin[c].add(n, csv.number(r, csv.index(c)), csv.number(r, csv.index(c + "_err")));
      }
    }
  }
  auto out = open_out(out_dir / "profiles.csv");
  out << "z_lo,z_hi,z";
  for (const auto& c : columns) out << "," << c << "," << c << "_err," << c << "_n";
  out << "\n";
  if (bins.empty()) return;
  for (long long key = bins.begin()->first; key <= bins.rbegin()->first; ++key) {
    const double z_lo = static_cast<double>(key) * bin_width;
    out << z_lo << "," << z_lo + bin_width << "," << z_lo + 0.5 * bin_width;
    const auto it = bins.find(key);
    for (const auto& c : columns) {
      const Pooled p = it == bins.end() ? Pooled{} : it->second[c];
      if (!(p.weight > 0)) {
        out << ",,,0";
        continue;
      }
      write_cell(out, p.mean());
      write_cell(out, p.weight > 1 ? p.error() : NAN);
      out << "," << std::llround(p.weight);
    }
    out << "\n";
  }
}

void merge_histogram(const std::vector<Segment>& segments, const fs::path& out_dir) {
  std::vector<std::pair<std::string, std::string>> edges;
  std::vector<Pooled> pooled;
  for (const auto& seg : segments) {
    const Csv csv = read_csv(seg.dir / "coverage_histogram.csv");
    if (edges.empty()) {
      for (const auto& row : csv.rows) edges.emplace_back(row.at(0), row.at(1));
      pooled.resize(edges.size());
    } else if (csv.rows.size() != edges.size()) {
      throw std::runtime_error((seg.dir / "coverage_histogram.csv").string() + ": " +
                               std::to_string(csv.rows.size()) + " bins, the first segment has " +
                               std::to_string(edges.size()));
    }
    const double w = static_cast<double>(seg.instants.time.size());
    for (std::size_t b = 0; b < csv.rows.size(); ++b) {
      pooled[b].add(w, csv.number(b, csv.index("fraction")), csv.number(b, csv.index("fraction_err")));
    }
  }
  auto out = open_out(out_dir / "coverage_histogram.csv");
  out << "coverage_lo,coverage_hi,fraction,fraction_err\n";
  for (std::size_t b = 0; b < edges.size(); ++b) {
    out << edges[b].first << "," << edges[b].second;
    write_cell(out, pooled[b].mean());
    write_cell(out, pooled[b].error());
    out << "\n";
  }
}

// Rows (species, partner, k) absent from a segment had fraction 0 there.
void merge_coordination(const std::vector<Segment>& segments, const fs::path& out_dir) {
  using Key = std::tuple<std::string, std::string, long long>;
  std::map<Key, Pooled> pooled;
  double total = 0;
  for (const auto& seg : segments) {
    const Csv csv = read_csv(seg.dir / "coordination.csv");
    const double w = static_cast<double>(seg.instants.time.size());
    total += w;
    for (std::size_t r = 0; r < csv.rows.size(); ++r) {
      const Key key{csv.rows[r].at(0), csv.rows[r].at(1), std::llround(csv.number(r, 2))};
      pooled[key].add(w, csv.number(r, 3), csv.number(r, 4));
    }
  }
  auto out = open_out(out_dir / "coordination.csv");
  out << "species,partner,k,fraction,fraction_err\n";
  for (const auto& [key, p] : pooled) {
    // Zero fractions of the segments without this row count in the weight.
    Pooled all = p;
    all.weight = total;
    out << std::get<0>(key) << "," << std::get<1>(key) << "," << std::get<2>(key);
    write_cell(out, all.mean());
    write_cell(out, all.error());
    out << "\n";
  }
}

struct Settings {
  std::vector<std::string> inputs;
  std::string out_dir;
  bool force = false;
  std::optional<std::string> reference;
  TimeRange range;
};

int run(const Settings& s) {
  if (s.inputs.empty()) throw std::runtime_error("give the analysis folders of the segments (see --help)");
  std::vector<Segment> segments;
  for (const auto& in : s.inputs) segments.push_back(read_segment(in));
  std::stable_sort(segments.begin(), segments.end(), [](const Segment& a, const Segment& b) {
    return a.instants.step.front() < b.instants.step.front();
  });
  for (std::size_t k = 1; k < segments.size(); ++k) {
    check_same_settings(segments[0], segments[k]);
    check_continues(segments[k - 1], segments[k]);
  }
  // Checked before any output is touched (an existing merge survives bad options).
  const TimeRange& range = s.range;
  if (!(range.from < range.to)) {
    throw std::runtime_error("--from " + std::to_string(range.from) + " must be before --to " +
                             std::to_string(range.to));
  }
  InstantTable table;
  for (const auto& seg : segments) {
    for (std::size_t r = 0; r < seg.instants.time.size(); ++r) {
      if (!range.contains(seg.instants.time[r])) continue;
      std::vector<std::pair<std::string, double>> row;
      for (std::size_t c = 0; c < seg.instants.columns.size(); ++c)
        row.emplace_back(seg.instants.columns[c], seg.instants.values[r][c]);
      table.add_row(seg.instants.time[r], seg.instants.step[r], row);
    }
  }
  if (table.time.empty()) {
    std::ostringstream msg;
    msg << "no instant of the segments (t = " << segments.front().instants.time.front() << " .. "
        << segments.back().instants.time.back() << " tau) lies in --from " << range.from << " --to "
        << range.to;
    throw std::runtime_error(msg.str());
  }
  const fs::path out(s.out_dir);
  for (const auto& seg : segments) {
    if (fs::exists(out) && fs::equivalent(out, seg.dir)) {
      throw std::runtime_error(out.string() + ": is one of the segments; give a new folder");
    }
  }
  {
    std::vector<fs::path> outputs;
    for (const char* name : {"summary.json", "instants.csv", "kinetic_energy.csv", "profiles.csv",
                             "coverage_histogram.csv", "coordination.csv"}) {
      outputs.push_back(out / name);
    }
    for (const char* name : kSeriesFiles) outputs.push_back(out / name);
    refuse_existing(outputs, s.force);
    // Replaced with --force: none of the earlier merge's files may survive
    // unless rewritten (profiles are left out of some merges, below).
    for (const auto& o : outputs) fs::remove(o);
  }
  fs::create_directories(out);

  table.write_csv(out / "instants.csv");
  const std::int64_t frames = concatenate_series(segments, "kinetic_energy.csv", out, true);
  for (const char* name : kSeriesFiles) {
    // The per-particle coverage is large and often left out: merged only if every segment has it.
    bool all = true;
    for (const auto& seg : segments) all = all && fs::exists(seg.dir / name);
    if (all) concatenate_series(segments, name, out, false, range);
  }
  // A segment's profiles are means over all its instants: usable only if the
  // window holds all of them.
  std::vector<Segment> whole;
  std::vector<std::string> left_out;
  for (const auto& seg : segments) {
    if (range.contains(seg.instants.time.front()) && range.contains(seg.instants.time.back())) {
      whole.push_back(seg);
    } else {
      left_out.push_back(seg.dir.string());
    }
  }
  const io::Json& first = segments.front().summary;
  const io::Json* settings = first.find("settings");
  const io::Json* bin_width = settings ? settings->find("bin_width") : nullptr;
  if (!bin_width || !bin_width->is_number()) {
    throw std::runtime_error((segments.front().dir / "summary.json").string() + ": no settings.bin_width");
  }
  if (!whole.empty()) {
    merge_profiles(whole, bin_width->as_number(), out);
    merge_histogram(whole, out);
    merge_coordination(whole, out);
  }

  std::vector<double> gap_tolerances;
  if (const io::Json* g = settings->find("gap_tolerances"); g && g->is_array()) {
    for (const auto& v : g->as_array()) gap_tolerances.push_back(v.as_number());
  }
  io::Json summary;
  summary["tool"] = "powderflow merge";
  if (const io::Json* f = first.find("format")) summary["format"] = *f;
  double z_lo = INFINITY, z_hi = -INFINITY;
  io::Json window;  // a local: references into summary do not survive its insertions
  window["source"] = "merged segments";
  for (const auto& seg : segments) {
    summary["merged_from"].push_back(seg.dir.string());
    if (const io::Json* in = seg.summary.find("inputs"); in && in->is_array()) {
      for (const auto& v : in->as_array()) summary["inputs"].push_back(v);
    }
    const io::Json* seg_settings = seg.summary.find("settings");
    const io::Json* range = seg_settings ? seg_settings->find("z_range") : nullptr;
    if (range && range->is_array() && range->as_array().size() == 2) {
      z_lo = std::min(z_lo, range->as_array()[0].as_number());
      z_hi = std::max(z_hi, range->as_array()[1].as_number());
    }
    io::Json part;
    part["folder"] = seg.dir.string();
    if (const io::Json* w = seg.summary.find("window")) {
      for (const char* key : {"source", "from_time", "to_time", "frames_in_window"}) {
        if (const io::Json* v = w->find(key)) part[key] = *v;
      }
    }
    window["segments"].push_back(part);
  }
  const auto window_value = [](const Segment& seg, const char* key) {
    const io::Json* w = seg.summary.find("window");
    const io::Json* v = w ? w->find(key) : nullptr;
    return v && v->is_number() ? v->as_number() : NAN;
  };
  const double seg_from = window_value(segments.front(), "from_time"),
               seg_to = window_value(segments.back(), "to_time");
  window["from_time"] = seg_from;
  window["to_time"] = seg_to;
  double in_window = 0;
  if (range.narrowed()) {
    // As analyze --from/--to: the first and last frame inside both windows.
    // kinetic_energy.csv lists every frame of a segment (a repeated one once).
    const TimeRange both{std::max(range.from, seg_from), std::min(range.to, seg_to)};
    double last = -INFINITY, first_in = NAN, last_in = NAN;
    for (const auto& seg : segments) {
      for (const double t : seg.kinetic_energy.column("time")) {
        if (t > last && both.contains(t)) {
          ++in_window;
          if (std::isnan(first_in)) first_in = t;
          last_in = t;
        }
        last = std::max(last, t);
      }
    }
    window["from_time"] = first_in;
    window["to_time"] = last_in;
    if (std::isfinite(range.from)) window["narrowed_from"] = range.from;
    if (std::isfinite(range.to)) window["narrowed_to"] = range.to;
    for (const auto& seg : whole) window["profiles_from"].push_back(seg.dir.string());
  } else {
    for (const auto& seg : segments) in_window += window_value(seg, "frames_in_window");
  }
  window["frames_in_window"] = in_window;
  for (const char* key : {"steady_window_tau", "steady_tolerance", "steady_blocks"}) {
    window[key] = window_value(segments.front(), key);
  }
  summary["window"] = window;
  summary["frames_total"] = frames;
  summary["instants"] = table.time.size();
  summary["instant_interval_tau"] = table.mean_interval();
  summary["first_instant_time"] = table.time.front();
  summary["last_instant_time"] = table.time.back();
  io::Json merged_settings = *settings;
  merged_settings["z_range"] = io::Json::array();
  merged_settings["z_range"].push_back(z_lo);
  merged_settings["z_range"].push_back(z_hi);
  summary["settings"] = merged_settings;
  add_summary_estimates(summary, table, gap_tolerances, s.reference);
  std::ofstream(out / "summary.json") << summary.dump();

  const auto q = table.estimate("flow_rate_bulk");
  std::cout << "merged " << segments.size() << " segments: " << table.time.size()
            << " instants (t = " << table.time.front() << " .. " << table.time.back() << " tau)\n"
            << "  Q_p = " << q.mean << " +- " << q.std_error << " d_p^3/tau\n"
            << "  n_pp = " << table.estimate("n_pp").mean << ", n_pl = " << table.estimate("n_pl").mean
            << ", n_ll = " << table.estimate("n_ll").mean << "\n  results in " << out.string() << "\n";
  if (!left_out.empty()) {
    std::cout << "  profiles, coverage histogram, coordination: "
              << (whole.empty()
                      ? "not written (no segment lies wholly in the window)"
                      : "from the " + std::to_string(whole.size()) + " segments wholly in the window")
              << "; partly outside:";
    for (const auto& dir : left_out) std::cout << " " << dir;
    std::cout << "\n";
  }
  return 0;
}

}  // namespace

int cmd_merge(const Args& args) {
  Settings s;
  po::options_description opts("powderflow merge ANALYSIS_DIR... --out DIR");
  opts.add_options()("help,h", "this help")("analysis", po::value(&s.inputs)->multitoken(),
                                            "analysis folders of the segments of one run (any order)")(
      "out,o", po::value(&s.out_dir)->required(), "output folder (the files of powderflow analyze)")(
      "reference", po::value<std::string>(), "reference run (folder or summary.json) for Q_p / Q_p0")(
      "force", po::bool_switch(&s.force), "overwrite an earlier merge in --out")(
      "from", po::value(&s.range.from), "average from time T (tau) only (default: every instant)")(
      "to", po::value(&s.range.to), "average up to time T (tau) only");
  const auto parsed = parse_options(
      args, opts, "analysis", -1,
      "Each segment is analysed on its own (powderflow analyze SEGMENT.h5 -o DIR); docs/analysis.md\n");
  if (!parsed) return 0;
  if (parsed->count("reference")) s.reference = (*parsed)["reference"].as<std::string>();
  return run(s);
}

}  // namespace powderflow::apps
