// End-to-end: a demo run carried in segment files (one through a
// checkpoint-only copy), each segment analysed on its own, merged by
// `powderflow merge`, against one analysis of the uninterrupted run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <optional>
#include <sstream>

#include "io/json.h"
#include "tests/apps/shell_program.h"

namespace powderflow {
namespace {

namespace fs = std::filesystem;

using apps_test::powderflow;
using apps_test::read_text;
using io::shell_word;

io::Json summary(const fs::path& dir) {
  return io::Json::parse(read_text(dir / "summary.json"), "summary.json");
}

// Numeric cells of a CSV keyed by its first `key_columns` cells (numbers to 1e-6).
std::map<std::string, std::vector<double>> csv_rows(const fs::path& path, int key_columns) {
  std::map<std::string, std::vector<double>> rows;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream s(line);
    std::string cell;
    while (std::getline(s, cell, ',')) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    std::string key;
    std::vector<double> values;
    for (std::size_t c = 0; c < cells.size(); ++c) {
      if (static_cast<int>(c) < key_columns) {
        // Bin edges rounded: 2.8e-17 and 0 are the same edge.
        char* end = nullptr;
        const double v = std::strtod(cells[c].c_str(), &end);
        key += (end == cells[c].c_str() ? cells[c] : std::to_string(std::llround(v * 1e6))) + "|";
      } else {
        values.push_back(cells[c].empty() ? NAN : std::stod(cells[c]));
      }
    }
    rows[key] = values;
  }
  return rows;
}

// Means of the merge equal those of the whole run's analysis (weighted means of
// means are the mean; the files carry 10 digits).
void expect_same_means(const fs::path& whole, const fs::path& merged, const std::string& name,
                       int key_columns, const std::vector<std::size_t>& mean_columns) {
  const auto a = csv_rows(whole / name, key_columns), b = csv_rows(merged / name, key_columns);
  ASSERT_EQ(a.size(), b.size()) << name;
  for (const auto& [key, va] : a) {
    const auto it = b.find(key);
    ASSERT_NE(it, b.end()) << name << ": row " << key;
    for (const auto c : mean_columns) {
      if (std::isnan(va[c])) {
        EXPECT_TRUE(std::isnan(it->second[c])) << name << " row " << key << " column " << c;
      } else {
        EXPECT_NEAR(va[c], it->second[c], 1e-9 * (1 + std::abs(va[c])))
            << name << " row " << key << " column " << c;
      }
    }
  }
}

TEST(MergeCommand, SegmentAnalysesMergeToTheAnalysisOfTheWholeRun) {
  const apps_test::Scratch dir("merge", "segments");
  const auto log = dir / "log";
  const std::string demo = shell_word(std::string(POWDERFLOW_SOURCE_DIR) + "/examples/demo.ini");
  const std::string common = " --quiet --set fill.settle_time=0.001 --set run.output_interval=0.0005";
  const auto path = [&](const std::string& name) { return shell_word(dir / name); };
  ASSERT_EQ(powderflow("run " + demo + " -o " + path("whole.h5") + common + " --set run.duration=0.004", log),
            0)
      << read_text(log);
  ASSERT_EQ(powderflow("run " + demo + " -o " + path("part.h5") + common + " --set run.duration=0.0015", log),
            0)
      << read_text(log);
  ASSERT_EQ(powderflow("run --quiet --restart " + path("part.h5") + " -o " + path("seg1.h5") +
                           " --set run.duration=0.003",
                       log),
            0)
      << read_text(log);
  ASSERT_EQ(
      powderflow(
          "run --quiet --restart " + path("seg1.h5") + " -o " + path("carry.h5") + " --checkpoint-only", log),
      0)
      << read_text(log);
  ASSERT_EQ(powderflow("run --quiet --restart " + path("carry.h5") + " -o " + path("seg2.h5") +
                           " --set run.duration=0.004",
                       log),
            0)
      << read_text(log);
  for (const char* name : {"whole", "part", "seg1", "seg2"}) {
    ASSERT_EQ(powderflow("analyze " + path(std::string(name) + ".h5") + " --all -o " +
                             path(std::string(name) + "_a"),
                         log),
              0)
        << read_text(log);
  }
  ASSERT_EQ(powderflow("merge " + path("seg2_a") + " " + path("part_a") + " " + path("seg1_a") + " -o " +
                           path("merged"),
                       log),
            0)
      << read_text(log);

  // Scalars: recomputed from the concatenated instants, so identical.
  const io::Json a = summary(dir / "whole_a"), m = summary(dir / "merged");
  EXPECT_EQ(m.find("instants")->as_number(), 9);
  EXPECT_EQ(m.find("frames_total")->as_number(), a.find("frames_total")->as_number());
  for (const char* section : {"contacts", "coverage", "flow", "kinetic_energy", "coordination_mean"}) {
    EXPECT_EQ(a.find(section)->dump(), m.find(section)->dump()) << section;
  }
  EXPECT_EQ(a.find("window")->find("travel_d_p")->dump(), m.find("window")->find("travel_d_p")->dump());
  for (const char* name : {"instants.csv", "flow_series.csv", "contacts.csv", "coverage_series.csv",
                           "coverage_particles.csv", "kinetic_energy.csv"}) {
    EXPECT_EQ(read_text(dir / "whole_a" / name), read_text(dir / "merged" / name)) << name;
  }
  // Profiles, histogram, coordination: weighted means.
  expect_same_means(dir / "whole_a", dir / "merged", "profiles.csv", 1,
                    {2, 4, 5, 7, 8, 10, 11, 13, 14, 16, 17, 19, 20, 22, 23, 25});
  expect_same_means(dir / "whole_a", dir / "merged", "coverage_histogram.csv", 2, {0});
  expect_same_means(dir / "whole_a", dir / "merged", "coordination.csv", 3, {0});

  // A narrower window (--from inside seg1): scalars and per-instant series are
  // those of the whole run analysed from that time; profiles, histogram and
  // coordination come from seg2 alone, the one segment wholly inside.
  std::vector<double> t1;
  {
    std::ifstream in(dir / "seg1_a" / "instants.csv");
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) t1.push_back(std::stod(line.substr(0, line.find(','))));
  }
  ASSERT_GE(t1.size(), 2u);
  std::ostringstream from;
  from << std::setprecision(17) << 0.5 * (t1[0] + t1[1]);
  ASSERT_EQ(
      powderflow("analyze " + path("whole.h5") + " --from " + from.str() + " -o " + path("whole_from"), log),
      0)
      << read_text(log);
  ASSERT_EQ(powderflow("merge " + path("seg2_a") + " " + path("part_a") + " " + path("seg1_a") + " --from " +
                           from.str() + " -o " + path("merged_from"),
                       log),
            0)
      << read_text(log);
  EXPECT_NE(read_text(log).find("from the 1 segments wholly in the window"), std::string::npos)
      << read_text(log);
  const io::Json af = summary(dir / "whole_from"), mf = summary(dir / "merged_from");
  EXPECT_LT(mf.find("instants")->as_number(), m.find("instants")->as_number());
  EXPECT_EQ(mf.find("instants")->as_number(), af.find("instants")->as_number());
  for (const char* section :
       {"contacts", "coverage", "flow", "kinetic_energy", "coordination_mean", "stationarity"}) {
    EXPECT_EQ(af.find(section)->dump(), mf.find(section)->dump()) << section;
  }
  for (const char* key : {"frames_in_window", "from_time", "to_time", "travel_d_p"}) {
    EXPECT_EQ(af.find("window")->find(key)->dump(), mf.find("window")->find(key)->dump()) << key;
  }
  for (const char* name : {"instants.csv", "flow_series.csv", "contacts.csv", "coverage_series.csv"}) {
    EXPECT_EQ(read_text(dir / "whole_from" / name), read_text(dir / "merged_from" / name)) << name;
  }
  expect_same_means(dir / "seg2_a", dir / "merged_from", "profiles.csv", 1,
                    {2, 4, 5, 7, 8, 10, 11, 13, 14, 16, 17, 19, 20, 22, 23, 25});
  expect_same_means(dir / "seg2_a", dir / "merged_from", "coordination.csv", 3, {0});
  // Narrower still: no segment wholly inside; an earlier merge's profiles do not survive --force.
  ASSERT_EQ(powderflow("merge " + path("seg1_a") + " " + path("part_a") + " --from " + from.str() + " -o " +
                           path("merged_from") + " --force",
                       log),
            0)
      << read_text(log);
  EXPECT_NE(read_text(log).find("not written (no segment lies wholly in the window)"), std::string::npos)
      << read_text(log);
  EXPECT_FALSE(fs::exists(dir / "merged_from" / "profiles.csv"));
  // Bad options leave an existing merge as it was, even with --force.
  const std::string kept = read_text(dir / "merged_from" / "summary.json");
  EXPECT_EQ(powderflow("merge " + path("seg1_a") + " --from 1e6 -o " + path("merged_from") + " --force", log),
            1);
  EXPECT_NE(read_text(log).find("lies in --from"), std::string::npos) << read_text(log);
  EXPECT_EQ(
      powderflow("merge " + path("seg1_a") + " --from 2 --to 1 -o " + path("merged_from") + " --force", log),
      1);
  EXPECT_NE(read_text(log).find("must be before --to"), std::string::npos) << read_text(log);
  EXPECT_EQ(read_text(dir / "merged_from" / "summary.json"), kept);

  // Refusals, each naming what is wrong.
  EXPECT_EQ(powderflow("merge " + path("part_a") + " " + path("seg2_a") + " -o " + path("gap"), log), 1);
  EXPECT_NE(read_text(log).find("after a gap"), std::string::npos) << read_text(log);
  EXPECT_EQ(powderflow("merge " + path("seg1_a") + " " + path("seg1_a") + " -o " + path("twice"), log), 1);
  EXPECT_NE(read_text(log).find("the analyses overlap"), std::string::npos) << read_text(log);
  ASSERT_EQ(
      powderflow("analyze " + path("seg1.h5") + " --all --bin-width 0.2 -o " + path("seg1_coarse"), log), 0);
  EXPECT_EQ(powderflow("merge " + path("part_a") + " " + path("seg1_coarse") + " -o " + path("mixed"), log),
            1);
  EXPECT_NE(read_text(log).find("settings.bin_width"), std::string::npos) << read_text(log);
  const std::string before = read_text(dir / "merged" / "summary.json");
  EXPECT_EQ(powderflow("merge " + path("part_a") + " " + path("seg1_a") + " -o " + path("merged"), log), 1);
  EXPECT_NE(read_text(log).find("exists; pass --force"), std::string::npos) << read_text(log);
  EXPECT_EQ(read_text(dir / "merged" / "summary.json"), before) << "an existing output is never touched";
  // A segment analysed before the layer-as-solid flow rate existed (its column
  // dropped here): the merge leaves that reading out rather than average it
  // over another window than Q_p's, and keeps everything else.
  fs::copy(dir / "part_a", dir / "part_old", fs::copy_options::recursive);
  {
    std::ifstream in(dir / "part_a" / "instants.csv");
    std::ofstream out(dir / "part_old" / "instants.csv");
    std::string line;
    std::optional<std::size_t> drop;
    while (std::getline(in, line)) {
      std::vector<std::string> cells;
      std::stringstream row(line);
      for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
      if (!drop) drop = std::find(cells.begin(), cells.end(), "flow_rate_layer") - cells.begin();
      ASSERT_LT(*drop, cells.size()) << "instants.csv has no flow_rate_layer column";
      cells.erase(cells.begin() + static_cast<std::ptrdiff_t>(*drop));
      for (std::size_t c = 0; c < cells.size(); ++c) out << (c ? "," : "") << cells[c];
      out << "\n";
    }
  }
  ASSERT_EQ(powderflow("merge " + path("seg2_a") + " " + path("part_old") + " " + path("seg1_a") + " -o " +
                           path("merged_old"),
                       log),
            0)
      << read_text(log);
  const io::Json mo = summary(dir / "merged_old");
  ASSERT_NE(m.find("flow")->find("flow_rate_layer"), nullptr);
  EXPECT_EQ(mo.find("flow")->find("flow_rate_layer"), nullptr);
  EXPECT_EQ(mo.find("flow")->find("flow_rate_bulk")->dump(), m.find("flow")->find("flow_rate_bulk")->dump());
  fs::remove(dir / "part_a" / "instants.csv");
  EXPECT_EQ(powderflow("merge " + path("part_a") + " " + path("seg1_a") + " -o " + path("old"), log), 1);
  EXPECT_NE(read_text(log).find("instants.csv: missing"), std::string::npos) << read_text(log);
}

}  // namespace
}  // namespace powderflow
