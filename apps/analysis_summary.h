// What `powderflow analyze` and `powderflow merge` share: the CSV files of an
// analysis folder read back, and the per-instant table every mean and error
// bar of summary.json is computed from (one code path for an analysis of one
// trajectory and for the merge of its segments' analyses).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "analysis/averaging/block_average.h"
#include "io/json.h"

namespace powderflow::apps {

// A CSV written by powderflow analyze: columns by header name. Cells stay
// text; number() names the file, line and column of a cell that is not one.
struct Csv {
  std::filesystem::path path;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;

  std::size_t index(const std::string& name) const;          // throws naming the file and column
  double number(std::size_t row, std::size_t column) const;  // empty cell: NaN
  std::vector<double> column(const std::string& name) const;
};
Csv read_csv(const std::filesystem::path& path);

// Scalars of every analysed instant: time, step, then named columns
// (contact counts, coverage, flow, coordination means, kinetic energy).
struct InstantTable {
  std::vector<std::string> columns;
  std::vector<double> time;
  std::vector<std::int64_t> step;
  std::vector<std::vector<double>> values;  // [row][column]; NaN: not defined at that instant

  // Columns new to this row are added (earlier rows NaN); missing ones are NaN.
  void add_row(double t, std::int64_t s, const std::vector<std::pair<std::string, double>>& row);
  bool has(const std::string& column) const;
  analysis::BlockEstimate estimate(const std::string& column) const;  // NaN cells skipped
  // Over rows [first, last) only.
  analysis::BlockEstimate estimate(const std::string& column, std::size_t first, std::size_t last) const;
  double sum(const std::string& column) const;
  // The column's defined cells and their times.
  struct Series {
    std::vector<double> time, value;
  };
  Series series(const std::string& column) const;
  double mean_interval() const;  // tau between instants; 0 for one instant

  // Round-trip exact (17 significant digits): merging segments reproduces the
  // estimates of one analysis of the whole run.
  void write_csv(const std::filesystem::path& path) const;
  static InstantTable from_csv(const Csv& csv);
};

std::string eps_text(double eps);
// "pp", "pl", "ll", "pb", "lb", "bb" for species codes (io/frame.h).
std::string pair_key(int a, int b);
// The species pairs counted, in column order.
const std::vector<std::pair<int, int>>& species_pairs();

// Adds the time-averaged sections of summary.json from the table: contacts,
// coordination_mean, coverage, flow (with the slip at the bed and the bulk's
// acceleration), kinetic_energy, window.travel_d_p, stationarity (the
// window's halves compared) and, with a reference run (folder or
// summary.json), flow_rate_ratio.
void add_summary_estimates(io::Json& summary, const InstantTable& table,
                           const std::vector<double>& gap_tolerances,
                           const std::optional<std::string>& reference);

}  // namespace powderflow::apps
