#include "apps/analysis_summary.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "analysis/averaging/steady_state.h"
#include "analysis/averaging/trend.h"
#include "io/frame.h"

namespace fs = std::filesystem;

namespace powderflow::apps {

using analysis::BlockAverager;
using analysis::BlockEstimate;

std::size_t Csv::index(const std::string& name) const {
  const auto it = std::find(header.begin(), header.end(), name);
  if (it == header.end()) throw std::runtime_error(path.string() + ": no column " + name);
  return static_cast<std::size_t>(it - header.begin());
}

double Csv::number(std::size_t row, std::size_t column) const {
  const auto& r = rows.at(row);
  if (column >= r.size() || r[column].empty()) return NAN;
  const std::string& cell = r[column];
  char* end = nullptr;
  const double v = std::strtod(cell.c_str(), &end);
  if (end != cell.c_str() + cell.size()) {
    throw std::runtime_error(path.string() + ":" + std::to_string(row + 2) + ": column " + header.at(column) +
                             ": '" + cell + "' is not a number");
  }
  return v;
}

std::vector<double> Csv::column(const std::string& name) const {
  const std::size_t k = index(name);
  std::vector<double> out;
  out.reserve(rows.size());
  for (std::size_t r = 0; r < rows.size(); ++r) out.push_back(number(r, k));
  return out;
}

Csv read_csv(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot read");
  Csv csv;
  csv.path = path;
  const auto split = [](const std::string& l) {
    std::vector<std::string> cells;
    std::stringstream s(l);
    std::string cell;
    while (std::getline(s, cell, ',')) cells.push_back(cell);
    if (!l.empty() && l.back() == ',') cells.emplace_back();
    return cells;
  };
  std::string line;
  if (std::getline(in, line)) csv.header = split(line);
  while (std::getline(in, line)) csv.rows.push_back(split(line));
  return csv;
}

void InstantTable::add_row(double t, std::int64_t s, const std::vector<std::pair<std::string, double>>& row) {
  std::vector<double> cells(columns.size(), NAN);
  for (const auto& [name, v] : row) {
    auto it = std::find(columns.begin(), columns.end(), name);
    if (it == columns.end()) {
      columns.push_back(name);
      for (auto& r : values) r.push_back(NAN);
      cells.push_back(NAN);
      it = columns.end() - 1;
    }
    cells[static_cast<std::size_t>(it - columns.begin())] = v;
  }
  time.push_back(t);
  step.push_back(s);
  values.push_back(std::move(cells));
}

bool InstantTable::has(const std::string& column) const {
  return std::find(columns.begin(), columns.end(), column) != columns.end();
}

BlockEstimate InstantTable::estimate(const std::string& column) const {
  return estimate(column, 0, values.size());
}

BlockEstimate InstantTable::estimate(const std::string& column, std::size_t first, std::size_t last) const {
  const auto it = std::find(columns.begin(), columns.end(), column);
  if (it == columns.end()) return {};
  const auto k = static_cast<std::size_t>(it - columns.begin());
  BlockAverager avg;
  for (std::size_t r = first; r < std::min(last, values.size()); ++r) {
    if (!std::isnan(values[r][k])) avg.add(values[r][k]);
  }
  return avg.estimate();
}

InstantTable::Series InstantTable::series(const std::string& column) const {
  Series out;
  const auto it = std::find(columns.begin(), columns.end(), column);
  if (it == columns.end()) return out;
  const auto k = static_cast<std::size_t>(it - columns.begin());
  for (std::size_t r = 0; r < values.size(); ++r) {
    if (std::isnan(values[r][k])) continue;
    out.time.push_back(time[r]);
    out.value.push_back(values[r][k]);
  }
  return out;
}

double InstantTable::sum(const std::string& column) const {
  const auto it = std::find(columns.begin(), columns.end(), column);
  if (it == columns.end()) return 0.0;
  const auto k = static_cast<std::size_t>(it - columns.begin());
  double total = 0.0;
  for (const auto& r : values) {
    if (!std::isnan(r[k])) total += r[k];
  }
  return total;
}

double InstantTable::mean_interval() const {
  return time.size() > 1 ? (time.back() - time.front()) / static_cast<double>(time.size() - 1) : 0.0;
}

void InstantTable::write_csv(const fs::path& path) const {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path.string() + ": cannot write");
  out << std::setprecision(std::numeric_limits<double>::max_digits10);
  out << "time,step";
  for (const auto& c : columns) out << "," << c;
  out << "\n";
  for (std::size_t r = 0; r < values.size(); ++r) {
    out << time[r] << "," << step[r];
    for (const double v : values[r]) {
      out << ",";
      if (!std::isnan(v)) out << v;
    }
    out << "\n";
  }
  if (!out) throw std::runtime_error(path.string() + ": write failed");
}

InstantTable InstantTable::from_csv(const Csv& csv) {
  if (csv.header.size() < 2 || csv.header[0] != "time" || csv.header[1] != "step") {
    throw std::runtime_error(csv.path.string() +
                             ": expected the columns time,step,... of powderflow analyze");
  }
  InstantTable t;
  t.columns.assign(csv.header.begin() + 2, csv.header.end());
  for (std::size_t r = 0; r < csv.rows.size(); ++r) {
    if (csv.rows[r].size() != csv.header.size()) {
      throw std::runtime_error(csv.path.string() + ":" + std::to_string(r + 2) + ": " +
                               std::to_string(csv.rows[r].size()) + " cells, expected " +
                               std::to_string(csv.header.size()));
    }
    t.time.push_back(csv.number(r, 0));
    t.step.push_back(static_cast<std::int64_t>(csv.number(r, 1)));
    std::vector<double> cells;
    for (std::size_t c = 2; c < csv.header.size(); ++c) cells.push_back(csv.number(r, c));
    t.values.push_back(std::move(cells));
  }
  return t;
}

std::string eps_text(double eps) {
  std::ostringstream s;
  s << eps;
  return s.str();
}

std::string pair_key(int a, int b) {
  static constexpr const char* kLetter[io::kNumSpecies] = {"p", "l", "b"};  // bulk, lubricant, bed
  return std::string(kLetter[std::min(a, b)]) + kLetter[std::max(a, b)];
}

const std::vector<std::pair<int, int>>& species_pairs() {
  static const std::vector<std::pair<int, int>> pairs = {
      {io::kBulk, io::kBulk}, {io::kBulk, io::kLubricant}, {io::kLubricant, io::kLubricant},
      {io::kBulk, io::kBed},  {io::kLubricant, io::kBed},  {io::kBed, io::kBed}};
  return pairs;
}

namespace {

io::Json estimate_json(const BlockEstimate& e, double sample_interval) {
  io::Json j;
  j["mean"] = e.mean;
  j["std_error"] = e.n > 1 ? e.std_error : std::nan("");
  j["tau_int"] = e.tau_int * sample_interval;
  j["tau_int_samples"] = e.tau_int;
  j["n"] = e.n;
  j["plateau"] = e.plateau;
  return j;
}

// The reference summary's mean and error of flow.KEY; nullopt when it has none
// (an analysis older than the key), an error naming the file if `required`.
std::optional<std::pair<double, double>> reference_flow(const std::string& path_text, const std::string& key,
                                                        bool required) {
  fs::path path(path_text);
  if (fs::is_directory(path)) path /= "summary.json";
  std::ifstream in(path);
  if (!in) throw std::runtime_error("--reference: cannot read " + path.string());
  std::stringstream text;
  text << in.rdbuf();
  const io::Json doc = io::Json::parse(text.str(), path.string());
  const io::Json* q = doc.find("flow");
  q = q ? q->find(key) : nullptr;
  if (!q || !q->find("mean") || !q->find("mean")->is_number()) {
    if (!required) return std::nullopt;
    throw std::runtime_error(path.string() + ": no flow." + key +
                             ".mean (not a powderflow analyze summary?)");
  }
  const io::Json* se = q->find("std_error");
  return std::pair{q->find("mean")->as_number(), se && se->is_number() ? se->as_number() : std::nan("")};
}

}  // namespace

void add_summary_estimates(io::Json& summary, const InstantTable& table,
                           const std::vector<double>& gap_tolerances,
                           const std::optional<std::string>& reference) {
  const double interval = table.mean_interval();
  const auto est = [&](const std::string& key) { return estimate_json(table.estimate(key), interval); };

  io::Json& contacts = summary["contacts"];
  for (const auto& [a, b] : species_pairs()) contacts["n_" + pair_key(a, b)] = est("n_" + pair_key(a, b));
  for (const double eps : gap_tolerances) {
    io::Json& within = contacts["gap_below_eps_min_radius"][eps_text(eps)];
    for (const auto& [a, b] : species_pairs()) {
      within["n_" + pair_key(a, b)] = est("n_" + pair_key(a, b) + "_gap_lt_" + eps_text(eps));
    }
  }
  for (int sp = 0; sp < io::kNumSpecies; ++sp) {
    for (int q = 0; q <= io::kNumSpecies; ++q) {
      const std::string partner =
          q < io::kNumSpecies ? io::kSpeciesNames[static_cast<std::size_t>(q)] : "all";
      const std::string key = "z_" + io::kSpeciesNames[static_cast<std::size_t>(sp)] + "_" + partner;
      if (table.estimate(key).n > 0) {
        summary["coordination_mean"][io::kSpeciesNames[static_cast<std::size_t>(sp)]][partner] = est(key);
      }
    }
  }
  io::Json& cov = summary["coverage"];
  cov["mean"] = est("coverage_mean");
  cov["std"] = est("coverage_std");
  cov["fraction_above_0.5"] = est("coverage_above_0.5");
  cov["fraction_above_0.9"] = est("coverage_above_0.9");
  cov["free_lubricant"] = est("free_lubricant");
  // Fell out of the chute (below the bed; analysis::drop_fallen): in no count above.
  summary["fallen"] = est("fallen");
  cov["fallbacks_total"] = table.sum("coverage_fallbacks");
  io::Json& fl = summary["flow"];
  for (const char* key : {"flow_rate_bulk", "thickness", "free_surface", "layer_bottom", "base",
                          "phi_reference", "surface_velocity", "mean_velocity_bulk"}) {
    fl[key] = est(key);
  }
  // The paper's width x thickness reading (analysis::FlowResult::layer_flow_rate),
  // only where every instant has it: a merge with segments analysed before it
  // would otherwise average it over another window than Q_p's.
  const bool layer = table.has("flow_rate_layer") && !table.values.empty() &&
                     table.estimate("flow_rate_layer").n == static_cast<std::int64_t>(table.values.size());
  if (layer) fl["flow_rate_layer"] = est("flow_rate_layer");
  if (table.has("slip_velocity")) {
    fl["slip_velocity"] = est("slip_velocity");
    const double v_s = table.estimate("surface_velocity").mean;
    if (v_s > 0) fl["slip_fraction"] = table.estimate("slip_velocity").mean / v_s;
  }
  // A steady flow has no trend in the bulk's mean velocity; a plug sliding
  // on a bed it cannot grip accelerates at a constant rate (docs/analysis.md "Trend").
  if (const auto v = table.series("mean_velocity_bulk"); v.time.size() >= 3) {
    const analysis::Trend a = analysis::linear_trend(v.time, v.value);
    io::Json& j = fl["acceleration_bulk"];
    j["slope"] = a.slope;
    j["std_error"] = a.std_error;
    j["z"] = a.std_error > 0 ? a.slope / a.std_error : (a.slope == 0 ? 0.0 : NAN);
    j["inefficiency"] = a.inefficiency;
  }
  // The paper averages over >= 2000 d_p of mean travel: the window's travel.
  summary["window"]["travel_d_p"] = table.estimate("mean_velocity_bulk").mean *
                                    (table.time.empty() ? 0.0 : table.time.back() - table.time.front());
  for (const char* key : {"height_bulk", "height_lubricant"}) {
    if (table.has(key)) summary["segregation"][key] = est(key);
  }
  summary["kinetic_energy"]["translational"] = est("ke_translational");
  summary["kinetic_energy"]["rotational"] = est("ke_rotational");
  // Stationarity: the means of the window's two halves. A flow still drifting
  // toward its steady state shows a difference of several standard errors
  // (|z| > 3: the window's mean is not the steady value; docs/analysis.md).
  const std::size_t half = table.values.size() / 2;
  std::optional<double> latest_start;
  std::string latest_key;
  for (const char* key :
       {"flow_rate_bulk", "thickness", "n_pp", "n_pl", "n_ll", "coverage_mean", "height_lubricant"}) {
    if (!table.has(key) || half < 2) continue;
    const BlockEstimate a = table.estimate(key, 0, half), b = table.estimate(key, half, table.values.size());
    io::Json j;
    j["first_half"]["mean"] = a.mean;
    j["first_half"]["std_error"] = a.std_error;
    j["second_half"]["mean"] = b.mean;
    j["second_half"]["std_error"] = b.std_error;
    const double spread = std::hypot(a.std_error, b.std_error);
    j["z"] = spread > 0 ? (b.mean - a.mean) / spread : (b.mean == a.mean ? 0.0 : NAN);
    // Where the quantity itself stops relaxing (MSER-5): a window start to try
    // (`analyze --from`, `merge --from`) when the halves disagree.
    const InstantTable::Series series = table.series(key);
    const analysis::Truncation cut = analysis::mser_truncation(series.value);
    if (cut.batches >= 4) {
      j["mser_start_time"] = series.time[cut.first];
      j["mser_at_limit"] = cut.at_limit;
      if (!latest_start || series.time[cut.first] > *latest_start) {
        latest_start = series.time[cut.first];
        latest_key = key;
      }
    }
    summary["stationarity"][key] = j;
  }
  if (latest_start) {
    summary["stationarity"]["suggested_from"] = *latest_start;
    summary["stationarity"]["suggested_from_set_by"] = latest_key;
  }
  if (reference) {
    const auto ratio_to_reference = [&](const std::string& key, const std::string& name, bool required) {
      const auto q0 = reference_flow(*reference, key, required);
      if (!q0) return;
      const auto q = table.estimate(key);
      const double ratio = q.mean / q0->first;
      io::Json& r = summary[name];
      r["reference"] = *reference;
      r["reference_flow_rate"] = q0->first;
      r["reference_std_error"] = q0->second;
      r["mean"] = ratio;
      r["std_error"] = std::abs(ratio) * std::hypot(q.std_error / q.mean, q0->second / q0->first);
    };
    ratio_to_reference("flow_rate_bulk", "flow_rate_ratio", true);
    if (layer) ratio_to_reference("flow_rate_layer", "flow_rate_layer_ratio", false);
  }
}

}  // namespace powderflow::apps
