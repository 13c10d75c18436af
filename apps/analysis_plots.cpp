#include "apps/analysis_plots.h"

#include <cmath>
#include <map>
#include <stdexcept>
#include <string>

#include "apps/analysis_summary.h"
#include "viz/chart.h"

namespace powderflow::apps {

namespace {

namespace fs = std::filesystem;

// A CSV as named columns of numbers (empty cells are NaN).
struct Table {
  fs::path path;
  std::map<std::string, std::vector<double>> columns;

  const std::vector<double>& at(const std::string& name) const {
    const auto it = columns.find(name);
    if (it == columns.end()) throw std::runtime_error(path.string() + ": no column '" + name + "'");
    return it->second;
  }
  bool has(const std::string& name) const { return columns.count(name) > 0; }
};

Table read_table(const fs::path& path) {
  if (!fs::exists(path)) throw std::runtime_error(path.string() + ": cannot open (run analyze first)");
  const Csv csv = read_csv(path);
  Table t{path, {}};
  for (const auto& name : csv.header) t.columns[name] = csv.column(name);
  return t;
}

// A profile series (value, z) over the bins with data, error bars along x.
viz::Series profile_series(const Table& t, const std::string& column, const std::string& label) {
  viz::Series s{.label = label};
  const auto& z = t.at("z");
  const auto& v = t.at(column);
  const auto& err = t.at(column + "_err");
  for (std::size_t b = 0; b < z.size(); ++b) {
    if (!std::isfinite(v[b])) continue;
    s.x.push_back(v[b]);
    s.y.push_back(z[b]);
    s.xerr.push_back(std::isfinite(err[b]) ? err[b] : 0.0);
  }
  return s;
}

void write_both(const viz::Chart& chart, const fs::path& png, std::vector<fs::path>& written) {
  viz::write_chart_png(chart, png);
  fs::path svg = png;
  svg.replace_extension(".svg");
  viz::write_chart_svg(chart, svg);
  written.push_back(png);
  written.push_back(svg);
}

}  // namespace

std::vector<fs::path> write_analysis_plots(const fs::path& dir) {
  std::vector<fs::path> written;
  const Table profiles = read_table(dir / "profiles.csv");
  {
    viz::Chart c{.title = "Packing fraction profile", .x_label = "packing fraction phi", .y_label = "z (d_p)"};
    for (const auto& [col, label] : {std::pair{"phi_bulk", "bulk"}, std::pair{"phi_lubricant", "lubricant"},
                                     std::pair{"phi_mobile", "bulk + lubricant"}, std::pair{"phi_bed", "bed"}}) {
      auto s = profile_series(profiles, col, label);
      if (!s.x.empty()) c.series.push_back(s);
    }
    write_both(c, dir / "profiles_phi.png", written);
  }
  for (const auto& [prefix, title, axis, file] :
       {std::tuple{"vx", "Velocity profile", "v_x (sqrt(g d_p))", "profiles_velocity.png"},
        std::tuple{"T", "Granular temperature profile", "T (g d_p)", "profiles_temperature.png"}}) {
    viz::Chart c{.title = title, .x_label = axis, .y_label = "z (d_p)"};
    for (const char* species : {"bulk", "lubricant"}) {
      const std::string col = std::string(prefix) + "_" + species;
      if (!profiles.has(col)) continue;
      auto s = profile_series(profiles, col, species);
      if (!s.x.empty()) c.series.push_back(s);
    }
    if (!c.series.empty()) write_both(c, dir / file, written);
  }
  {
    const Table h = read_table(dir / "coverage_histogram.csv");
    viz::Series bars{.label = "bulk particles", .style = viz::SeriesStyle::kBars};
    const auto &lo = h.at("coverage_lo"), &hi = h.at("coverage_hi"), &f = h.at("fraction"),
               &err = h.at("fraction_err");
    for (std::size_t b = 0; b < lo.size(); ++b) {
      bars.x.push_back(0.5 * (lo[b] + hi[b]));
      bars.y.push_back(f[b]);
      bars.yerr.push_back(std::isfinite(err[b]) ? err[b] : 0.0);
    }
    viz::Chart c{.title = "Coating coverage of bulk particles", .x_label = "coverage (fraction of surface)",
                 .y_label = "fraction of bulk particles", .series = {bars}};
    c.legend = false;
    write_both(c, dir / "coverage_histogram.png", written);
  }
  {
    const Table t = read_table(dir / "contacts.csv");
    viz::Chart c{.title = "Contacts per instant", .x_label = "time (tau)", .y_label = "n_pp (bulk-bulk)",
                 .y2_label = "n_pl, n_ll"};
    c.series.push_back({.label = "n_pp", .x = t.at("time"), .y = t.at("n_pp")});
    c.series.push_back({.label = "n_pl", .x = t.at("time"), .y = t.at("n_pl"), .axis = viz::Axis::kRight});
    c.series.push_back({.label = "n_ll", .x = t.at("time"), .y = t.at("n_ll"), .axis = viz::Axis::kRight});
    write_both(c, dir / "contacts_series.png", written);
  }
  {
    const Table t = read_table(dir / "kinetic_energy.csv");
    viz::Chart c{.title = "Kinetic energy", .x_label = "time (tau)", .y_label = "kinetic energy (m_p g d_p)"};
    c.series.push_back({.label = "translational", .x = t.at("time"), .y = t.at("ke_translational"),
                        .style = viz::SeriesStyle::kLine});
    c.series.push_back({.label = "rotational", .x = t.at("time"), .y = t.at("ke_rotational"),
                        .style = viz::SeriesStyle::kLine});
    write_both(c, dir / "kinetic_energy.png", written);
  }
  return written;
}

}  // namespace powderflow::apps
