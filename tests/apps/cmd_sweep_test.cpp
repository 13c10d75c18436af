// End-to-end: `powderflow sweep` on the demo scene (24 bulk particles, a few
// hundred steps per case): the report and its sections, resuming a killed
// sweep, bad --vary, the report in a real browser, and the LIGGGHTS path
// under mpirun.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <map>
#include <numbers>
#include <sstream>
#include <thread>
#include <vector>

#include "io/h5md_reader.h"
#include "io/json.h"
#include "io/scene.h"
#include "io/shell_word.h"
#include "tests/apps/shell_program.h"

namespace powderflow {
namespace {

namespace fs = std::filesystem;
using apps_test::read_text;
using apps_test::shell;
using io::shell_word;

const std::string kScene = std::string(POWDERFLOW_SOURCE_DIR) + "/examples/demo.ini";
const std::string kSceneArg = shell_word(kScene);  // as a command's word
// Short cases: 0.02 tau settling + 0.04 tau flow at the demo's dt = 1e-5,
// a frame (and a checkpoint) every 0.005 tau.
const std::string kShort =
    " --set fill.settle_time=0.02 --set run.duration=0.04 --set run.output_interval=0.005 --set "
    "run.flush_every=1";

apps_test::Scratch scratch(const std::string& name) { return {"sweep", name}; }

// Run from the log's (scratch) folder, which no source tree lies below: the report names the scene
// relative to the working folder when it lies below it, so a test launched from the source root
// (or from a folder above a clone) would otherwise read other commands.
int sweep(const std::string& args, const fs::path& log) {
  return shell(
      "cd " + shell_word(log.parent_path()) + " && " + shell_word(POWDERFLOW_BINARY) + " sweep " + args, log);
}

io::Json summary_of(const fs::path& case_dir) {
  return io::Json::parse(read_text(case_dir / "analysis" / "summary.json"), "summary.json");
}

// The summary means two sweeps of the same physics must agree on.
const std::vector<std::vector<const char*>> kComparedMeans = {{"flow", "flow_rate_bulk", "mean"},
                                                              {"flow", "thickness", "mean"},
                                                              {"contacts", "n_pp", "mean"},
                                                              {"contacts", "n_pl", "mean"},
                                                              {"contacts", "n_ll", "mean"},
                                                              {"coverage", "mean", "mean"},
                                                              {"kinetic_energy", "translational", "mean"}};

double at(const io::Json& j, const std::vector<const char*>& path) {
  const io::Json* v = &j;
  for (const char* key : path) {
    v = v->find(key);
    if (v == nullptr) throw std::runtime_error(std::string("summary has no ") + key);
  }
  return v->as_number();
}

std::string decode_base64(const std::string& text) {
  std::string out;
  int bits = 0;
  unsigned value = 0;
  for (const char c : text) {
    const auto pos = std::string("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/").find(c);
    if (pos == std::string::npos) break;  // '=' padding
    value = (value << 6) | static_cast<unsigned>(pos);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((value >> bits) & 0xff);
    }
  }
  return out;
}

// Starts `powderflow sweep ARGS` in the background: the sweep itself (exec),
// not a shell, so that a signal reaches it.
pid_t start_sweep(const std::string& args, const fs::path& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string cmd =
        "exec " + shell_word(POWDERFLOW_BINARY) + " sweep " + args + " > " + shell_word(log) + " 2>&1";
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

// Waits (up to 60 s) until `ready()` and `traj` holds a checkpoint and `frames` frames.
bool wait_for_frames(const fs::path& traj, std::size_t frames, const std::function<bool()>& ready) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (!ready()) continue;
    try {
      const io::H5mdReader r(traj.string());
      if (r.has_checkpoint() && r.num_frames() >= frames) return true;
    } catch (const std::exception&) {
      // not created or not flushed yet
    }
  }
  return false;
}

const std::string kCase0 = "case_lubricant.number_ratio=0";
const std::string kCase10 = "case_lubricant.number_ratio=10";
const std::string kCase100 = "case_lubricant.number_ratio=100";

// One uninterrupted tiny sweep shared by the tests that read it. ctest runs
// each test in its own process: the first makes the sweep, the others find it
// finished (the sweep skips finished cases) unless it is older than the
// programs, i.e. made by a previous build. A lock serialises ctest -j.
class TinySweep : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() / ("powderflow_sweep_test_" + apps_test::build_tag() +
                                                     " tiny"));  // a space, as scratch()
    fs::create_directories(*dir_);
    const int lock = open((*dir_ / "lock").c_str(), O_CREAT | O_RDWR, 0644);
    flock(lock, LOCK_EX);
    const fs::path plan = *dir_ / "out" / "sweep.json";
    if (fs::exists(plan) && (fs::last_write_time(plan) < fs::last_write_time(POWDERFLOW_BINARY) ||
                             fs::last_write_time(plan) < fs::last_write_time("/proc/self/exe"))) {
      fs::remove_all(*dir_ / "out");
    }
    status_ = sweep(
        kSceneArg + " --vary lubricant.number_ratio=0,10,100 --out " + shell_word(*dir_ / "out") + kShort,
        *dir_ / "log.txt");
    flock(lock, LOCK_UN);
    close(lock);
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path out() { return *dir_ / "out"; }
  static inline fs::path* dir_ = nullptr;
  static inline int status_ = -1;
};

// A case whose engine recorded a steady state is reported as steady and
// averaged from that time (a band no sampled energy leaves: steady after one
// 0.005 tau window); with run.after_steady its run ends early, and a second
// sweep counts it finished.
TEST(Sweep, ASteadyCaseIsReportedSteady) {
  const auto dir = scratch("steady");
  const std::string args =
      kSceneArg + " --vary lubricant.number_ratio=0 --out " + shell_word(dir / "out") + kShort +
      " --set run.steady_window=0.005 --set run.steady_tolerance=0.99 --set run.steady_blocks=1"
      " --set run.after_steady=0.015";
  ASSERT_EQ(sweep(args, dir / "log.txt"), 0) << read_text(dir / "log.txt");
  ASSERT_EQ(sweep(args, dir / "log2.txt"), 0) << read_text(dir / "log2.txt");
  EXPECT_NE(read_text(dir / "log2.txt").find("skipped (finished"), std::string::npos)
      << read_text(dir / "log2.txt");
  const std::string md = read_text(dir / "out" / "report.md");
  EXPECT_EQ(md.find("**Not steady:**"), std::string::npos);
  EXPECT_NE(md.find("| yes |"), std::string::npos) << md.substr(0, 2000);
  const io::Json info = io::Json::parse(read_text(dir / "out" / kCase0 / "case.json"), "case.json");
  EXPECT_TRUE(info.find("window")->find("steady")->as_bool());
  EXPECT_NEAR(at(summary_of(dir / "out" / kCase0), {"window", "from_time"}), 0.0, 1e-9);
  EXPECT_NEAR(at(summary_of(dir / "out" / kCase0), {"window", "to_time"}), 0.015, 1e-9)
      << "ended by after_steady";
}

// The mean of an analysis's instants.csv column over the rows from time `from`.
double mean_from(const fs::path& instants, const std::string& column, double from) {
  std::istringstream text(read_text(instants));
  std::string line, cell;
  std::getline(text, line);
  std::vector<std::string> header;
  for (std::istringstream h(line); std::getline(h, cell, ',');) header.push_back(cell);
  const auto col = static_cast<std::size_t>(std::find(header.begin(), header.end(), column) - header.begin());
  double sum = 0;
  int n = 0;
  while (std::getline(text, line)) {
    std::vector<double> row;
    for (std::istringstream r(line); std::getline(r, cell, ',');)
      row.push_back(cell.empty() ? NAN : std::stod(cell));
    if (row.at(0) >= from) sum += row.at(col), ++n;
  }
  return n ? sum / n : NAN;
}

// Two short cases (N_r = 0, 10) with a frame every 0.0005 tau: 40 instants in
// the window (the last half), enough for the block averages and MSER-5.
std::string two_dense_cases(const fs::path& out) {
  return kSceneArg + " --vary lubricant.number_ratio=0,10 --out " + shell_word(out) +
         " --set fill.settle_time=0.02 --set run.duration=0.04 --set run.output_interval=0.0005"
         " --set run.flush_every=10";
}

// Fig. 2 is also read from each case's MSER-5 start (stationarity.suggested_from):
// the flows accelerate from rest over the whole window, so the later window
// starts past the window's start, and the report's ratio from there is the
// two cases' ⟨Q_p⟩ over their own later windows.
TEST(Sweep, Fig2IsAlsoReadFromEachCasesMserStart) {
  const auto dir = scratch("late_window");
  const std::string args = two_dense_cases(dir / "out");
  ASSERT_EQ(sweep(args, dir / "log.txt"), 0) << read_text(dir / "log.txt");
  const std::string md = read_text(dir / "out" / "report.md");
  const auto table = md.find("| MSER-5 start (τ) |");
  ASSERT_NE(table, std::string::npos) << md.substr(0, 3000);
  const auto row_of = [&](const std::string& value) {
    const auto at_row = md.find("\n| " + value + " | ", table);
    return at_row == std::string::npos ? std::string()
                                       : md.substr(at_row + 1, md.find('\n', at_row + 1) - at_row - 1);
  };
  const std::string case10 = "case_lubricant.number_ratio=10";
  double late[2];
  int k = 0;
  for (const auto& c : {kCase0, case10}) {
    const io::Json summary = summary_of(dir / "out" / c);
    const double from = at(summary, {"stationarity", "suggested_from"});
    EXPECT_GT(from, at(summary, {"window", "from_time"}) + 1e-9) << c;
    late[k++] = mean_from(dir / "out" / c / "analysis" / "instants.csv", "flow_rate_bulk", from);
    std::ostringstream start;
    start << std::setprecision(4) << from;
    EXPECT_NE(row_of(c == kCase0 ? "0" : "10").find(" | " + start.str() + " | "), std::string::npos)
        << row_of(c == kCase0 ? "0" : "10") << "\nMSER start " << start.str();
  }
  std::ostringstream base_q, q10, ratio;
  base_q << std::setprecision(3) << late[0];
  q10 << std::setprecision(3) << late[1];
  ratio << std::setprecision(3) << late[1] / late[0];
  EXPECT_NE(row_of("0").find(" | " + base_q.str() + " ± "), std::string::npos) << row_of("0") << "\n"
                                                                               << base_q.str();
  EXPECT_NE(row_of("10").find(" | " + q10.str() + " ± "), std::string::npos) << row_of("10") << "\n"
                                                                             << q10.str();
  EXPECT_NE(row_of("10").find(" | " + ratio.str() + " ± "), std::string::npos) << row_of("10") << "\n"
                                                                               << ratio.str();
  EXPECT_NE(md.find("solid flux is also shown averaged from where each case's quantities stop relaxing"),
            std::string::npos);
  // A flow accelerating from rest has no stationary tail: MSER-5 cuts at its limit, and the report says so.
  for (const auto& c : {kCase0, case10}) {
    EXPECT_TRUE(summary_of(dir / "out" / c)
                    .find("stationarity")
                    ->find("flow_rate_bulk")
                    ->find("mser_at_limit")
                    ->as_bool())
        << c;
  }
  EXPECT_NE(md.find("At N_r = 0, N_r = 10 MSER-5 found no stationary tail"), std::string::npos);
}

// An error bar without a block-averaging plateau is a lower bound: the report
// marks it (†) and names it with its correlation time, exactly where the
// case's summary says plateau = false. Flipping the flag in one summary and
// rewriting the report (the sweep skips finished cases) flips the mark.
TEST(Sweep, MarksErrorBarsWithoutABlockPlateau) {
  const auto dir = scratch("no_plateau");
  const std::string args = two_dense_cases(dir / "out");
  ASSERT_EQ(sweep(args, dir / "log.txt"), 0) << read_text(dir / "log.txt");
  const fs::path summary_path = dir / "out" / kCase0 / "analysis" / "summary.json";
  // The base case's row of the results table: its ⟨Q_p⟩ cell, and the paragraph on lower bounds.
  const auto check = [&](bool plateau, const io::Json& summary) {
    const std::string md = read_text(dir / "out" / "report.md");
    const auto table = md.find("| ⟨Q_p⟩ (d_p³/τ) | ⟨Q_p⟩ halves (z) |");
    ASSERT_NE(table, std::string::npos);
    const auto row_at = md.find("\n| 0 | ", table);
    ASSERT_NE(row_at, std::string::npos);
    const std::string row = md.substr(row_at + 1, md.find('\n', row_at + 1) - row_at - 1);
    std::ostringstream q;
    q << std::setprecision(3) << at(summary, {"flow", "flow_rate_bulk", "mean"}) << " ± ";
    const auto cell = row.find(" | " + q.str());
    ASSERT_NE(cell, std::string::npos) << row << "\n" << q.str();
    const std::string text = row.substr(cell + 3, row.find(" | ", cell + 3) - cell - 3);
    EXPECT_EQ(text.find("†") == std::string::npos, plateau) << text;
    std::ostringstream named;
    const double tau = at(summary, {"flow", "flow_rate_bulk", "tau_int"});
    const double independent = at(summary, {"flow", "flow_rate_bulk", "n"}) /
                               (1 + 2 * at(summary, {"flow", "flow_rate_bulk", "tau_int_samples"}));
    named << "N_r = 0: ⟨Q_p⟩ (τ_int ≥ " << std::setprecision(3) << tau << " τ, ≤ " << std::setprecision(4)
          << std::round(independent) << " independent samples)";
    EXPECT_EQ(md.find(named.str()) == std::string::npos, plateau) << named.str();
    if (!plateau) {
      EXPECT_NE(md.find("**† Error bars that are lower bounds:**"), std::string::npos);
    }
  };
  io::Json summary = summary_of(dir / "out" / kCase0);
  const bool plateau = summary.find("flow")->find("flow_rate_bulk")->find("plateau")->as_bool();
  check(plateau, summary);
  summary["flow"]["flow_rate_bulk"]["plateau"] = !plateau;
  std::ofstream(summary_path) << summary.dump();
  ASSERT_EQ(sweep(args, dir / "log2.txt"), 0) << read_text(dir / "log2.txt");
  EXPECT_NE(read_text(dir / "log2.txt").find("skipped (finished"), std::string::npos);
  check(!plateau, summary);
  // --status says it too, on the case's line.
  ASSERT_EQ(sweep("--status " + shell_word(dir / "out"), dir / "status.txt"), 0)
      << read_text(dir / "status.txt");
  const std::string status = read_text(dir / "status.txt");
  const auto line = status.find("  " + kCase0 + ": ");
  ASSERT_NE(line, std::string::npos) << status;
  const auto q_line = status.find("<Q_p> = ", line);
  ASSERT_NE(q_line, std::string::npos) << status;
  EXPECT_EQ(status.substr(q_line, status.find('\n', q_line) - q_line).find("the error is a lower bound") ==
                std::string::npos,
            !plateau)
      << status;
}

TEST_F(TinySweep, ProducesTheReportWithAllSections) {
  ASSERT_EQ(status_, 0) << read_text(*dir_ / "log.txt");
  const std::string md = read_text(out() / "report.md");
  for (const char* section : {"## Results per case", "## Steady state: kinetic energy", "## Fig. 2",
                              "## Fig. 3", "## Fig. 4", "## Coating coverage", "fully coated (> 90 %)",
                              "free lubricant", "## Packing-fraction and velocity profiles",
                              "## Comparison with the paper", "## Run parameters and reductions",
                              "## Basal slip and acceleration"}) {
    EXPECT_NE(md.find(section), std::string::npos) << "report.md lacks " << section;
  }
  // Fig. 3 shows the paper's N_r that the sweep has: 0 and 100, not 10.
  EXPECT_TRUE(fs::exists(out() / "figures" / "fig3_snapshot_0.png"));
  EXPECT_TRUE(fs::exists(out() / "figures" / "fig3_snapshot_100.png"));
  EXPECT_FALSE(fs::exists(out() / "figures" / "fig3_snapshot_10.png"));
  // The drifts over the window: free lubricant (cases with lubricant) and flow rate.
  EXPECT_NE(md.find("](figures/free_lubricant_series.png)"), std::string::npos);
  EXPECT_NE(md.find("](figures/flow_rate_series.png)"), std::string::npos);
  // ... and the comparison judges the paper's adhesion by them.
  const auto adhesion = md.find("| lubricant adheres to the bulk by cohesion (N_r ≤ 300) |");
  ASSERT_NE(adhesion, std::string::npos);
  const std::string row = md.substr(adhesion, md.find('\n', adhesion) - adhesion);
  EXPECT_NE(row.find("N_r = 10: "), std::string::npos) << row;
  EXPECT_NE(row.find("N_r = 100: "), std::string::npos) << row;
  EXPECT_TRUE(row.find("**agree**") != std::string::npos || row.find("**disagree**") != std::string::npos) << row;
  // 0.04 tau of flow is far from steady: the report must say so.
  EXPECT_NE(md.find("**Not steady:**"), std::string::npos);
  // ... and the flow, accelerating from rest, is faster in the second half of the window.
  EXPECT_NE(md.find("⟨Q_p⟩ halves (z)"), std::string::npos);
  EXPECT_NE(md.find("**Drifting:**"), std::string::npos);
  EXPECT_NE(md.find("rises with N_r up to the peak (N_r ≤ 300)"), std::string::npos) << "three cases below 300";
  EXPECT_GT(at(summary_of(out() / kCase0), {"stationarity", "flow_rate_bulk", "z"}), 3);
  // ... its bulk speeding up, named in the slip table's verdict. In 0.04 tau
  // the spheres have not yet fallen from the fill lattice onto the bed: free
  // fall along the slope, a = g sin 24 deg, mu_eff = 0.
  EXPECT_GT(at(summary_of(out() / kCase0), {"flow", "acceleration_bulk", "z"}), 3);
  EXPECT_NEAR(at(summary_of(out() / kCase0), {"flow", "acceleration_bulk", "slope"}),
              std::sin(24 * std::numbers::pi / 180), 1e-6);
  EXPECT_NE(md.find("**Accelerating:**"), std::string::npos);
  EXPECT_NE(md.find("N_r = 0 (a = "), std::string::npos);
  // Lubricant counts are N_r x 24 bulk particles (the scene).
  EXPECT_NE(md.find("| 10 | 24 | 240 |"), std::string::npos);
  EXPECT_NE(md.find("| 100 | 24 | 2400 |"), std::string::npos);
  // The averaging window is the last half of the flow: from 0.02 tau.
  for (const auto& c : {kCase0, kCase100}) {
    EXPECT_NEAR(at(summary_of(out() / c), {"window", "from_time"}), 0.02, 1e-9) << c;
  }
  // Q_p/Q_p0 of the base case is 1 by definition.
  EXPECT_NE(md.find("| 0 | 24 | 0 |"), std::string::npos);
  // The paper's width x thickness reading has its own ratio column: the N_r = 100 row
  // carries the ratio of the two cases' flow.flow_rate_layer.
  ASSERT_NE(md.find("| layer-as-solid ratio |"), std::string::npos);
  std::ostringstream layer;
  layer << std::setprecision(3)
        << at(summary_of(out() / kCase100), {"flow", "flow_rate_layer", "mean"}) /
               at(summary_of(out() / kCase0), {"flow", "flow_rate_layer", "mean"});
  const auto row100 = md.find("| 100 | 24 | 2400 |");
  ASSERT_NE(row100, std::string::npos);
  EXPECT_NE(md.substr(row100, md.find('\n', row100) - row100).find("| " + layer.str() + " ± "),
            std::string::npos)
      << layer.str();
  // ... and its own peak verdict in the comparison with the paper (below N_r = 300: not testable).
  const auto layer_peak = md.find("| Fig. 2, layer read as solid | non-monotonic, peak near N_r ≈ 300");
  ASSERT_NE(layer_peak, std::string::npos);
  EXPECT_NE(md.substr(layer_peak, md.find('\n', layer_peak) - layer_peak).find("not testable"),
            std::string::npos);
}

TEST_F(TinySweep, HtmlIsSelfContainedAndEmbedsTheSameImages) {
  ASSERT_EQ(status_, 0);
  const std::string html = read_text(out() / "report.html");
  EXPECT_EQ(html.find("http://"), std::string::npos);
  EXPECT_EQ(html.find("https://"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  // Plain searches: std::regex recurses per character and overflows the stack on long data URIs.
  const std::string md = read_text(out() / "report.md");
  std::vector<std::string> files;
  for (auto p = md.find("](figures/"); p != std::string::npos; p = md.find("](figures/", p + 1)) {
    files.push_back(md.substr(p + 2, md.find(')', p) - p - 2));
  }
  std::vector<std::string> embedded;
  const std::string prefix = "src=\"data:image/png;base64,";
  for (auto p = html.find("<img"); p != std::string::npos; p = html.find("<img", p + 1)) {
    const auto src = html.find(prefix, p);
    ASSERT_NE(src, std::string::npos) << "an <img> without a PNG data URI";
    const auto begin = src + prefix.size();
    embedded.push_back(html.substr(begin, html.find('"', begin) - begin));
  }
  ASSERT_EQ(embedded.size(), files.size());
  ASSERT_GE(files.size(), 12u);  // KE, Figs. 2, 3 (x2), 4, coverage x2, series x2, profiles x2, thickness
  for (std::size_t k = 0; k < files.size(); ++k) {
    EXPECT_EQ(decode_base64(embedded[k]), read_text(out() / files[k])) << files[k];
  }
}

// The report in a real browser: scripts/report_check.sh (headless Chromium,
// offline). A copy with one image's data cut short must fail the check.
TEST_F(TinySweep, OpensInHeadlessChromiumAndABrokenImageFails) {
  ASSERT_EQ(status_, 0);
  const std::string check = shell_word(std::string(POWDERFLOW_SOURCE_DIR) + "/scripts/report_check.sh") + " ";
  const int ok = shell("sh " + check + shell_word(out() / "report.html"), *dir_ / "check.txt");
  if (ok == 77)
    GTEST_SKIP() << "chromium is not installed (apt-get install chromium): "
                 << read_text(*dir_ / "check.txt");
  EXPECT_EQ(ok, 0) << read_text(*dir_ / "check.txt");

  std::string html = read_text(out() / "report.html");
  const auto data = html.find("base64,") + 7;
  html.replace(data, 64, "AAAA");  // the PNG signature and header are gone
  std::ofstream(*dir_ / "broken.html") << html;
  const int broken = shell("sh " + check + shell_word(*dir_ / "broken.html"), *dir_ / "broken.txt");
  EXPECT_EQ(broken, 1) << read_text(*dir_ / "broken.txt");
  EXPECT_NE(read_text(*dir_ / "broken.txt").find("broken=1"), std::string::npos)
      << read_text(*dir_ / "broken.txt");
}

// Kill the sweep once the first case is analysed and the second has a
// checkpoint; the rerun must skip the first, continue the second, and end with
// the summaries of the uninterrupted sweep.
// One N_r = 0 case, steady at once, into DIR/out: with a 0.015 tau window
// (shorter) and then a 0.03 tau one (longer).
struct WindowSweeps {
  explicit WindowSweeps(const fs::path& dir)
      : base(kSceneArg + " --vary lubricant.number_ratio=0 " + kShort +
             " --set run.steady_window=0.005 --set run.steady_tolerance=0.99 --set run.steady_blocks=1"),
        shorter(base + " --out " + shell_word(dir / "out") + " --set run.after_steady=0.015"),
        longer(base + " --out " + shell_word(dir / "out") + " --set run.after_steady=0.03") {}
  std::string base, shorter, longer;
};

// A longer run.after_steady continues a finished case from its checkpoint
// (in place, the same trajectory as a case run that long at once); any other
// change of the physics is refused.
TEST(Sweep, ALongerWindowLengthensAFinishedCaseInPlace) {
  const auto dir = scratch("lengthen");
  const WindowSweeps w(dir);
  const std::string &base = w.base, &longer = w.longer;
  ASSERT_EQ(sweep(w.shorter, dir / "log1.txt"), 0) << read_text(dir / "log1.txt");
  ASSERT_NEAR(at(summary_of(dir / "out" / kCase0), {"window", "to_time"}), 0.015, 1e-9);
  ASSERT_EQ(sweep(longer, dir / "log2.txt"), 0) << read_text(dir / "log2.txt");
  EXPECT_NE(read_text(dir / "log2.txt").find(kCase0 + ": continuing from its checkpoint"), std::string::npos)
      << read_text(dir / "log2.txt");
  EXPECT_NEAR(at(summary_of(dir / "out" / kCase0), {"window", "to_time"}), 0.03, 1e-9);

  const std::string at_once = base + " --out " + shell_word(dir / "once") + " --set run.after_steady=0.03";
  ASSERT_EQ(sweep(at_once, dir / "log3.txt"), 0) << read_text(dir / "log3.txt");
  const io::Json lengthened = summary_of(dir / "out" / kCase0), once = summary_of(dir / "once" / kCase0);
  EXPECT_EQ(at(lengthened, {"flow", "flow_rate_bulk", "mean"}), at(once, {"flow", "flow_rate_bulk", "mean"}));
  EXPECT_EQ(at(lengthened, {"contacts", "n_pp", "mean"}), at(once, {"contacts", "n_pp", "mean"}));
  EXPECT_EQ(at(lengthened, {"kinetic_energy", "translational", "mean"}),
            at(once, {"kinetic_energy", "translational", "mean"}));

  EXPECT_NE(sweep(longer + " --set contact.poisson_ratio=0.25", dir / "log4.txt"), 0);
  EXPECT_NE(read_text(dir / "log4.txt").find("only run.duration and run.after_steady may change"),
            std::string::npos)
      << read_text(dir / "log4.txt");
}

// A case folder whose run.h5 was made with other physics (here: copied from
// another sweep's) is refused, naming the file and what may differ, and the
// file is left as it was; one that differs in the stability checks only is
// this case's trajectory and is analysed.
TEST(Sweep, ATrajectoryOfOtherPhysicsIsRefusedAndLeftAsItIs) {
  const auto dir = scratch("other_physics");
  const std::string base = kSceneArg + " --vary lubricant.number_ratio=0" + kShort;
  ASSERT_EQ(sweep(base + " --out " + shell_word(dir / "a"), dir / "a.txt"), 0) << read_text(dir / "a.txt");
  const fs::path made = dir / "a" / kCase0 / "run.h5";
  const auto place = [&](const std::string& out) {
    fs::create_directories(dir / out / kCase0);
    fs::copy_file(made, dir / out / kCase0 / "run.h5");
    return dir / out / kCase0 / "run.h5";
  };
  const fs::path other = place("b");
  ASSERT_EQ(sweep(base + " --set contact.poisson_ratio=0.25 --out " + shell_word(dir / "b"), dir / "b.txt"),
            1);
  const std::string log = read_text(dir / "b.txt");
  EXPECT_NE(
      log.find(other.string() + " was made with other scene parameters than this sweep's case (only "
                                "run.duration, run.after_steady, run.max_overlap and run.check_every may "
                                "change)"),
      std::string::npos)
      << log;
  EXPECT_EQ(read_text(other), read_text(made));
  EXPECT_FALSE(fs::exists(dir / "b" / kCase0 / "analysis"));

  place("c");
  ASSERT_EQ(sweep(base + " --set run.max_overlap=0.3 --set run.check_every=7 --out " + shell_word(dir / "c"),
                  dir / "c.txt"),
            0)
      << read_text(dir / "c.txt");
  EXPECT_EQ(at(summary_of(dir / "c" / kCase0), {"flow", "flow_rate_bulk", "mean"}),
            at(summary_of(dir / "a" / kCase0), {"flow", "flow_rate_bulk", "mean"}));
}

// A case parked (--park), its trajectory gone (another machine: only carry/
// and the case's small files committed), continued by the same sweep command
// from the carried checkpoint and analysed by merging the segments: the same
// means and errors as the case run at once.
TEST(Sweep, AParkedCaseContinuesOnAnotherMachineToTheSameAnalysis) {
  const auto dir = scratch("carry");
  const WindowSweeps w(dir);
  const std::string &base = w.base, &longer = w.longer;
  ASSERT_EQ(sweep(w.shorter, dir / "log1.txt"), 0) << read_text(dir / "log1.txt");
  // Under the longer window the case is unfinished: park it.
  ASSERT_EQ(sweep(longer + " --park", dir / "log2.txt"), 0) << read_text(dir / "log2.txt");
  EXPECT_NE(read_text(dir / "log2.txt").find(kCase0 + ": parked at t = 0.015"), std::string::npos)
      << read_text(dir / "log2.txt");
  EXPECT_NE(read_text(dir / "log2.txt").find("scene.ini, case.json, wall.json"), std::string::npos)
      << read_text(dir / "log2.txt");
  const fs::path case_dir = dir / "out" / kCase0;
  ASSERT_TRUE(fs::exists(case_dir / "carry" / "checkpoint.h5"));
  EXPECT_FALSE(fs::exists(case_dir / "run.h5"));
  EXPECT_LT(fs::file_size(case_dir / "carry" / "checkpoint.h5"), 200000u);
  // The other machine: no trajectory.
  for (const auto& e : fs::directory_iterator(case_dir)) {
    if (e.path().extension() == ".h5") fs::remove(e.path());
  }
  fs::remove_all(case_dir / "analysis");
  ASSERT_EQ(sweep(longer, dir / "log3.txt"), 0) << read_text(dir / "log3.txt");
  EXPECT_NE(read_text(dir / "log3.txt").find(kCase0 + ": continuing from carry/checkpoint.h5"),
            std::string::npos)
      << read_text(dir / "log3.txt");

  const std::string at_once = base + " --out " + shell_word(dir / "once") + " --set run.after_steady=0.03";
  ASSERT_EQ(sweep(at_once, dir / "log4.txt"), 0) << read_text(dir / "log4.txt");
  const io::Json carried = summary_of(case_dir), once = summary_of(dir / "once" / kCase0);
  EXPECT_EQ(carried.find("tool")->as_string(), "powderflow merge");
  EXPECT_NEAR(at(carried, {"window", "from_time"}), at(once, {"window", "from_time"}), 1e-12);
  EXPECT_NEAR(at(carried, {"window", "to_time"}), 0.03, 1e-9);
  for (const char* section : {"flow", "contacts", "kinetic_energy", "coverage"}) {
    EXPECT_EQ(carried.find(section)->dump(), once.find(section)->dump()) << section;
  }
  // Finished and carried: the next run skips it, on this machine or without run.h5.
  ASSERT_EQ(sweep(longer, dir / "log5.txt"), 0) << read_text(dir / "log5.txt");
  EXPECT_NE(read_text(dir / "log5.txt").find(kCase0 + ": skipped (finished"), std::string::npos)
      << read_text(dir / "log5.txt");
  fs::remove(case_dir / "run.h5");
  ASSERT_EQ(sweep(longer, dir / "log6.txt"), 0) << read_text(dir / "log6.txt");
  EXPECT_NE(read_text(dir / "log6.txt").find(kCase0 + ": skipped (finished: carried to t = 0.03"),
            std::string::npos)
      << read_text(dir / "log6.txt");
  EXPECT_NE(read_text(dir / "out" / "report.md").find("fig3_snapshot_0.png"), std::string::npos)
      << "the snapshot comes from the carried checkpoint";
  // Only carry/ moved (no analysis/, no case.json): merged again, and the report is written.
  const std::string merged_once = read_text(case_dir / "analysis" / "summary.json");
  fs::remove_all(case_dir / "analysis");
  fs::remove(case_dir / "case.json");
  ASSERT_EQ(sweep(longer, dir / "log6b.txt"), 0) << read_text(dir / "log6b.txt");
  EXPECT_NE(read_text(dir / "log6b.txt").find(kCase0 + ": analysed (merged its carried segments)"),
            std::string::npos)
      << read_text(dir / "log6b.txt");
  EXPECT_EQ(read_text(case_dir / "analysis" / "summary.json"), merged_once);
  const io::Json info = io::Json::parse(read_text(case_dir / "case.json"), "case.json");
  EXPECT_TRUE(info.find("window")->find("steady")->as_bool());
  EXPECT_NEAR(info.find("window")->find("from_time")->as_number(), at(once, {"window", "from_time"}), 1e-9);
  // The sweep folder moved to another clone: the scene's folder differs, the plan is the same.
  const fs::path moved = dir / "clone" / "examples";
  fs::create_directories(moved);
  fs::copy_file(kScene, moved / "demo.ini");
  std::string moved_args = longer;
  moved_args.replace(moved_args.find(kSceneArg), kSceneArg.size(), shell_word(moved / "demo.ini"));
  ASSERT_EQ(sweep(moved_args, dir / "log7.txt"), 0) << read_text(dir / "log7.txt");
  EXPECT_NE(read_text(dir / "log7.txt").find(kCase0 + ": skipped (finished"), std::string::npos)
      << read_text(dir / "log7.txt");
  fs::copy_file(kScene, moved / "other.ini");
  moved_args.replace(moved_args.find("demo.ini"), 8, "other.ini");
  EXPECT_NE(sweep(moved_args, dir / "log8.txt"), 0);
  EXPECT_NE(read_text(dir / "log8.txt").find("holds another sweep"), std::string::npos)
      << read_text(dir / "log8.txt");
}

// SIGTERM to a sweep: the running case stops at its next frame and is parked
// as --park parks it (no frame lost: the carried checkpoint is the last frame
// written), the next case does not start, and the sweep exits 128 + 15. The
// same command continues it to exactly the analysis of the case run at once.
TEST(Sweep, ASignalledSweepParksItsRunningCase) {
  const auto dir = scratch("signal");
  const fs::path out = dir / "out";
  const WindowSweeps w(dir);
  const std::string plan = kSceneArg + " --vary lubricant.number_ratio=0,10" + kShort +
                           " --set run.steady_window=0.005 --set run.steady_tolerance=0.99 --set "
                           "run.steady_blocks=1 --out " +
                           shell_word(out) + " --set run.duration=1000";
  const pid_t pid = start_sweep(plan + " --set run.after_steady=1000", dir / "first.txt");
  ASSERT_GE(pid, 0);
  // Signal once the steady window has frames (so the parked segment carries an analysis).
  const bool running = wait_for_frames(out / kCase0 / "run.h5", 5, [] { return true; });
  // While it runs, --status times the run from its start line to run.h5's last write
  // (the log's clock has whole seconds: give it two).
  std::this_thread::sleep_for(std::chrono::milliseconds(2100));
  ASSERT_EQ(sweep("--status " + shell_word(out), dir / "status0.txt"), 0) << read_text(dir / "status0.txt");
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(running) << read_text(dir / "first.txt");
  ASSERT_TRUE(WIFEXITED(status)) << "killed instead of stopping:\n" << read_text(dir / "first.txt");
  EXPECT_EQ(WEXITSTATUS(status), 128 + SIGTERM) << read_text(dir / "first.txt");
  // The commit list names the run record, which the next machine appends to.
  EXPECT_NE(read_text(dir / "first.txt").find("scene.ini, case.json, wall.json"), std::string::npos)
      << read_text(dir / "first.txt");
  const std::string log = read_text(out / "sweep.log");
  EXPECT_NE(log.find(kCase0 + ": stopped at t = "), std::string::npos) << log;
  EXPECT_NE(log.find(kCase0 + ": parked at t = "), std::string::npos) << log;
  EXPECT_NE(log.find("stopped before starting: case_lubricant.number_ratio=10"), std::string::npos) << log;
  EXPECT_EQ(log.find("case_lubricant.number_ratio=10: running"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(out / "report.md"));
  EXPECT_FALSE(fs::exists(out / kCase0 / "run.h5"));
  const fs::path carried = out / kCase0 / "carry" / "checkpoint.h5";
  ASSERT_TRUE(fs::exists(carried));
  double t_stop = 0;
  for (const auto& e : fs::directory_iterator(out / kCase0)) {
    if (e.path().extension() != ".h5") continue;  // the parked segment, segment-STEP.h5
    const io::H5mdReader segment(e.path().string());
    t_stop = segment.times().back();
    EXPECT_EQ(segment.read_checkpoint().frame.step, segment.steps().back())
        << "a checkpoint at the last frame";
  }
  ASSERT_GT(t_stop, 0.0) << "no parked segment";
  EXPECT_EQ(io::H5mdReader(carried.string()).times().back(), t_stop);
  bool has_segment_analysis = false;
  for (const auto& e : fs::directory_iterator(out / kCase0 / "carry")) {
    has_segment_analysis |= fs::exists(e.path() / "summary.json");
  }
  EXPECT_TRUE(has_segment_analysis);
  ASSERT_EQ(sweep("--status " + shell_word(out), dir / "status1.txt"), 0) << read_text(dir / "status1.txt");
  const std::string parked = read_text(dir / "status1.txt");
  const io::Json first_record =
      io::Json::parse(read_text(out / kCase0 / "wall.json"), "wall.json after the stop");
  ASSERT_EQ(first_record.find("runs")->as_array().size(), 1u) << first_record.dump();
  std::ostringstream first_hours;
  first_hours.precision(3);
  first_hours << at(first_record.find("runs")->as_array()[0], {"wall_seconds"}) / 3600;
  EXPECT_NE(parked.find("      wall time of its recorded runs (wall.json): " + first_hours.str() +
                        " h over 1 run\n"),
            std::string::npos)
      << parked;
  EXPECT_NE(parked.find(kCase0 + ": carried at t = "), std::string::npos) << parked;
  EXPECT_NE(parked.find("(1 segment analysis; the sweep command continues it); steady from"),
            std::string::npos)
      << parked;
  EXPECT_NE(parked.find("last segment segment-000000000000 over"), std::string::npos) << parked;
  EXPECT_NE(parked.find("case_lubricant.number_ratio=10: not started"), std::string::npos) << parked;
  EXPECT_NE(parked.find("0 of 2 cases finished; no report yet"), std::string::npos) << parked;
  // What is left, timed by the stopped run's log line: T tau of flow (with the filling) in S s.
  const std::string running_status = read_text(dir / "status0.txt");
  EXPECT_NE(running_status.find("      to go: "), std::string::npos) << running_status;
  EXPECT_NE(running_status.find("this run so far (sweep.log): 0 -> "), std::string::npos) << running_status;
  double t_logged = 0.0, seconds = -1.0;
  ASSERT_EQ(std::sscanf(log.c_str() + log.find(kCase0 + ": stopped at t = ") + kCase0.size(),
                        ": stopped at t = %lf tau after %lf s", &t_logged, &seconds),
            2)
      << log;
  EXPECT_EQ(t_logged, t_stop);
  const auto text = [](double x, int digits) {
    std::ostringstream t;
    t.precision(digits);
    t << x;
    return t.str();
  };
  const std::string to_go =
      "      to go: " + text(1000 - t_stop, 4) + " tau of flow, to t = 1000 tau (run.duration)";
  EXPECT_NE(parked.find(to_go), std::string::npos) << parked;
  EXPECT_GE(seconds, 2.0);
  EXPECT_NE(parked.find("its last run (sweep.log): 0 -> " + text(t_stop, 6) + " tau in " + text(seconds, 6) +
                        " s with the filling, " + text(seconds / t_stop, 3) + " s per tau: about "),
            std::string::npos)
      << parked;
  EXPECT_EQ(parked.find("case_lubricant.number_ratio=10: not started\n      to go"), std::string::npos)
      << parked;

  // Continued to a window that ends after the stop, against the case run at once.
  std::ostringstream window;
  window << " --set run.after_steady=" << std::setprecision(17) << 0.005 * std::ceil(t_stop / 0.005 + 2);
  ASSERT_EQ(sweep(plan + window.str(), dir / "second.txt"), 0) << read_text(dir / "second.txt");
  EXPECT_NE(read_text(dir / "second.txt").find(kCase0 + ": continuing from carry/checkpoint.h5"),
            std::string::npos)
      << read_text(dir / "second.txt");
  EXPECT_TRUE(fs::exists(out / "report.md"));
  // Both runs of the carried case are in its record, and the report's wall time is every run's.
  const io::Json record = io::Json::parse(read_text(out / kCase0 / "wall.json"), "wall.json");
  ASSERT_EQ(record.find("runs")->as_array().size(), 2u) << record.dump();
  const io::Json &stopped = record.find("runs")->as_array()[0], &resumed = record.find("runs")->as_array()[1];
  EXPECT_EQ(stopped.find("ended")->as_string().rfind("stopped ", 0), 0u);
  EXPECT_EQ(resumed.find("ended")->as_string().rfind("finished ", 0), 0u);
  EXPECT_EQ(at(stopped, {"from_time"}), 0.0);
  EXPECT_EQ(at(stopped, {"to_time"}), t_stop);
  EXPECT_EQ(at(resumed, {"from_time"}), t_stop);
  EXPECT_NEAR(at(stopped, {"wall_seconds"}), seconds, 0.5) << "sweep.log rounds to whole seconds";
  const double last_run = at(io::Json::parse(read_text(out / kCase0 / "case.json"), "case.json"),
                             {"run", "wall_seconds"}),
               other_case = at(io::Json::parse(read_text(out / kCase10 / "case.json"), "case.json"),
                               {"run", "wall_seconds"});
  EXPECT_EQ(at(resumed, {"wall_seconds"}), last_run);
  const std::string report = read_text(out / "report.md");
  const auto row = report.find("| wall time of the runs | – | ");
  ASSERT_NE(row, std::string::npos) << report;
  double reported = 0;
  ASSERT_EQ(std::sscanf(report.c_str() + row, "| wall time of the runs | – | %lf s", &reported), 1);
  EXPECT_NEAR(reported, at(stopped, {"wall_seconds"}) + last_run + other_case, 1e-3 * reported);
  EXPECT_NE(report.find("(sum over 3 runs of the cases, as recorded by the sweep)", row), std::string::npos)
      << report.substr(row, 200);
  EXPECT_NE(report.find("| machine | – | " + stopped.find("machine")->as_string() + " |"), std::string::npos)
      << report.substr(row, 300);
  EXPECT_NE(stopped.find("machine")->as_string().find(" hardware threads"), std::string::npos);
  ASSERT_EQ(sweep(w.base + " --out " + shell_word(dir / "once") + " --set run.duration=1000" + window.str(),
                  dir / "third.txt"),
            0)
      << read_text(dir / "third.txt");
  ASSERT_EQ(sweep("--status " + shell_word(out), dir / "status2.txt"), 0) << read_text(dir / "status2.txt");
  const std::string finished = read_text(dir / "status2.txt");
  EXPECT_NE(finished.find(kCase0 + ": finished: run.h5 to t = "), std::string::npos) << finished;
  EXPECT_NE(finished.find("(carried: 2 segment analyses)"), std::string::npos) << finished;
  EXPECT_NE(finished.find("h over 2 runs\n"), std::string::npos) << finished;
  EXPECT_NE(finished.find("case_lubricant.number_ratio=10: finished: run.h5 to t = "), std::string::npos)
      << finished;
  EXPECT_NE(finished.find("x the first case's"), std::string::npos) << finished;
  EXPECT_NE(finished.find("2 of 2 cases finished; report: "), std::string::npos) << finished;
  EXPECT_EQ(finished.find("to go:"), std::string::npos) << finished;
  const io::Json continued = summary_of(out / kCase0), once = summary_of(dir / "once" / kCase0);
  EXPECT_NEAR(at(continued, {"window", "to_time"}), at(once, {"window", "to_time"}), 1e-12);
  for (const char* section : {"flow", "contacts", "kinetic_energy", "coverage"}) {
    EXPECT_EQ(continued.find(section)->dump(), once.find(section)->dump()) << section;
  }
  // The folder read where the plan's scene file is not (another clone): the cases' own scene.ini.
  const std::string elsewhere = (dir / "elsewhere" / "demo.ini").string();
  const auto moved = [&](std::string text) {
    return text.replace(text.find(kScene), kScene.size(), elsewhere);
  };
  const std::string plan_moved = moved(read_text(out / "sweep.json"));
  std::ofstream(out / "sweep.json") << plan_moved;
  ASSERT_EQ(sweep("--status " + shell_word(out), dir / "status3.txt"), 0) << read_text(dir / "status3.txt");
  EXPECT_EQ(read_text(dir / "status3.txt"), moved(finished));
}

// A sweep stopped with SIGSTOP for 3 s and continued: wall.json records the
// pause apart from the run's wall time, sweep.log's pause and stop lines say
// it, and --status leaves it out of the case's wall time and of the pace it
// times the rest by, both while the run goes on and after it stopped.
TEST(Sweep, APausedRunIsTimedWithoutItsPause) {
  const auto dir = scratch("pause");
  const fs::path out = dir / "out";
  const std::time_t started = std::time(nullptr);
  const pid_t pid = start_sweep(kSceneArg + " --vary lubricant.number_ratio=0" + kShort +
                                    " --set run.duration=1000 --out " + shell_word(out),
                                dir / "run.txt");
  ASSERT_GE(pid, 0);
  const bool running = wait_for_frames(out / kCase0 / "run.h5", 2, [] { return true; });
  kill(pid, SIGSTOP);
  std::this_thread::sleep_for(std::chrono::seconds(3));
  kill(pid, SIGCONT);
  std::this_thread::sleep_for(std::chrono::seconds(1));
  // While it runs on, --status times it so far without the pause (sweep.log's pause line).
  ASSERT_EQ(sweep("--status " + shell_word(out), dir / "running.txt"), 0) << read_text(dir / "running.txt");
  const double since_start = std::difftime(std::time(nullptr), started);
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(running) << read_text(dir / "run.txt");
  const std::string running_text = read_text(dir / "running.txt");
  const auto so_far = running_text.find("this run so far (sweep.log): 0 -> ");
  ASSERT_NE(so_far, std::string::npos) << running_text;
  double t_so_far = 0.0, seconds_so_far = 0.0;
  ASSERT_EQ(std::sscanf(running_text.c_str() + so_far, "this run so far (sweep.log): 0 -> %lf tau in %lf s",
                        &t_so_far, &seconds_so_far),
            2)
      << running_text;
  EXPECT_LE(seconds_so_far, since_start - 1.5) << running_text;
  ASSERT_TRUE(WIFEXITED(status)) << read_text(dir / "run.txt");
  const io::Json record = io::Json::parse(read_text(out / kCase0 / "wall.json"), "wall.json");
  ASSERT_EQ(record.find("runs")->as_array().size(), 1u) << record.dump();
  const io::Json& run = record.find("runs")->as_array()[0];
  const double wall = at(run, {"wall_seconds"}), paused = at(run, {"paused_seconds"});
  EXPECT_NEAR(paused, 3.0, 0.5) << record.dump();
  EXPECT_GT(wall - paused, 0.9) << "the second it ran after the pause, and the time before it";
  const std::string log = read_text(out / "sweep.log");
  double t_logged = 0.0, logged_wall = 0.0, logged_paused = 0.0;
  ASSERT_EQ(std::sscanf(log.c_str() + log.find(kCase0 + ": stopped at t = ") + kCase0.size(),
                        ": stopped at t = %lf tau after %lf s, %lf s of it paused", &t_logged, &logged_wall,
                        &logged_paused),
            3)
      << log;
  EXPECT_EQ(logged_wall, std::round(wall));
  EXPECT_EQ(logged_paused, std::round(paused));
  EXPECT_NE(log.find(kCase0 + ": was paused (SIGSTOP) for " +
                     std::to_string(static_cast<int>(std::round(paused))) + " s, not counted in the pace\n"),
            std::string::npos)
      << log;
  ASSERT_EQ(sweep("--status " + shell_word(out), dir / "status.txt"), 0) << read_text(dir / "status.txt");
  const std::string status_text = read_text(dir / "status.txt");
  const auto text = [](double x, int digits) {
    std::ostringstream t;
    t.precision(digits);
    t << x;
    return t.str();
  };
  EXPECT_NE(
      status_text.find("wall time of its recorded runs (wall.json): " + text((wall - paused) / 3600, 3) +
                       " h over 1 run, not counting " + text(paused / 3600, 3) + " h paused\n"),
      std::string::npos)
      << status_text;
  EXPECT_NE(status_text.find("its last run (sweep.log): 0 -> " + text(t_logged, 6) + " tau in " +
                             text(logged_wall - logged_paused, 6) + " s with the filling"),
            std::string::npos)
      << status_text;
}

TEST_F(TinySweep, KilledSweepResumesWithoutRerunningFinishedCases) {
  ASSERT_EQ(status_, 0);
  const auto dir = scratch("resume");
  const fs::path killed = dir / "out";
  const std::string args =
      kSceneArg + " --vary lubricant.number_ratio=0,100 --out " + shell_word(killed) + kShort;
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = start_sweep(args, dir / "first.txt");
  ASSERT_GE(pid, 0);
  const bool second_has_checkpoint = wait_for_frames(killed / kCase100 / "run.h5", 3, [&] {
    return read_text(killed / "sweep.log").find(kCase0 + ": analysed") != std::string::npos;
  });
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  const double first_sweep_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(second_has_checkpoint) << read_text(dir / "first.txt");
  const double t_killed = io::H5mdReader((killed / kCase100 / "run.h5").string()).times().back();
  ASSERT_FALSE(fs::exists(killed / kCase100 / "analysis" / "summary.json"));
  const auto h5_time = fs::last_write_time(killed / kCase0 / "run.h5");
  const auto summary_time = fs::last_write_time(killed / kCase0 / "analysis" / "summary.json");

  ASSERT_EQ(sweep(args, dir / "second.txt"), 0) << read_text(dir / "second.txt");
  const std::string log = read_text(killed / "sweep.log");
  EXPECT_NE(log.find(kCase0 + ": skipped (finished"), std::string::npos) << log;
  EXPECT_NE(log.find(kCase100 + ": continuing from its checkpoint"), std::string::npos) << log;
  // The killed run is recorded, timed to run.h5's last write, before the run that finished it.
  EXPECT_NE(log.find(kCase100 + ": killed run recorded in wall.json"), std::string::npos) << log;
  const io::Json record = io::Json::parse(read_text(killed / kCase100 / "wall.json"), "wall.json");
  ASSERT_EQ(record.find("runs")->as_array().size(), 2u) << record.dump();
  const io::Json &lost = record.find("runs")->as_array()[0], &rest = record.find("runs")->as_array()[1];
  EXPECT_EQ(lost.find("ended")->as_string().rfind("killed ", 0), 0u) << record.dump();
  EXPECT_EQ(at(lost, {"from_time"}), 0.0);
  EXPECT_EQ(at(lost, {"to_time"}), t_killed);
  EXPECT_GE(at(lost, {"wall_seconds"}), 0.0);
  EXPECT_LE(at(lost, {"wall_seconds"}), first_sweep_seconds + 1.0) << "the log's clock has whole seconds";
  EXPECT_EQ(rest.find("ended")->as_string().rfind("finished ", 0), 0u) << record.dump();
  EXPECT_LE(at(rest, {"from_time"}), t_killed);
  const io::Json case0_record = io::Json::parse(read_text(killed / kCase0 / "wall.json"), "wall.json");
  EXPECT_EQ(case0_record.find("runs")->as_array().size(), 1u)
      << "the finished case, skipped, not recorded again";
  // A run killed just after its trajectory was complete (a start line, no end line) is recorded
  // once: the record's own log line ends it.
  {
    const std::time_t now = std::time(nullptr);
    char stamp[32];
    std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
    std::ofstream(killed / "sweep.log", std::ios::app) << stamp << " " << kCase0 << ": running\n";
  }
  for (int k = 0; k < 2; ++k) {
    ASSERT_EQ(sweep(args, dir / ("again" + std::to_string(k) + ".txt")), 0);
    const io::Json again = io::Json::parse(read_text(killed / kCase0 / "wall.json"), "wall.json");
    EXPECT_EQ(again.find("runs")->as_array().size(), 2u) << "pass " << k << ": " << again.dump();
  }
  EXPECT_EQ(fs::last_write_time(killed / kCase0 / "run.h5"), h5_time);
  EXPECT_EQ(fs::last_write_time(killed / kCase0 / "analysis" / "summary.json"), summary_time);
  EXPECT_TRUE(fs::exists(killed / "report.html"));

  // Same physics as the uninterrupted sweep (its cases 0 and 100).
  for (const auto& c : {kCase0, kCase100}) {
    const io::Json a = summary_of(killed / c), b = summary_of(out() / c);
    for (const auto& path : kComparedMeans) {
      const double x = at(a, path), y = at(b, path);
      EXPECT_NEAR(x, y, 1e-9 * std::max(1.0, std::abs(y)))
          << c << " " << *path.begin() << "." << *(path.begin() + 1);
    }
  }
}

// --jobs 3: the three cases run side by side (each starts before any is
// analysed) and give the analyses of the one-after-another sweep, bit for bit.
TEST_F(TinySweep, CasesSideBySideGiveTheSameAnalyses) {
  ASSERT_EQ(status_, 0);
  const auto dir = scratch("jobs");
  const fs::path out = dir / "out";
  ASSERT_EQ(sweep(kSceneArg + " --vary lubricant.number_ratio=0,10,100 --out " + shell_word(out) + kShort +
                      " --jobs 3",
                  dir / "log.txt"),
            0)
      << read_text(dir / "log.txt");
  const std::string log = read_text(out / "sweep.log");
  const auto first_analysed = log.find(": analysed");
  ASSERT_NE(first_analysed, std::string::npos) << log;
  for (const std::string& c : {kCase0, std::string("case_lubricant.number_ratio=10"), kCase100}) {
    EXPECT_LT(log.find(c + ": running"), first_analysed) << c << " did not start alongside the others:\n"
                                                         << log;
    const io::Json a = summary_of(out / c), b = summary_of(TinySweep::out() / c);
    for (const auto& path : kComparedMeans) {
      EXPECT_EQ(at(a, path), at(b, path)) << c << " " << path[0] << "." << path[1];
    }
    const io::Json info = io::Json::parse(read_text(out / c / "case.json"), "case.json");
    EXPECT_EQ(at(info, {"run", "jobs"}), 3) << c;
  }
  EXPECT_TRUE(fs::exists(out / "report.html"));
}

// --interim on an unfinished sweep: a finished case as it is, a carried one as
// its carried segments merged so far (snapshot from its carried checkpoint), a
// case not started left out and named; the sweep's own report is not written.
// Once every case is finished the same command gives the plain report.
TEST(Sweep, AnInterimReportShowsCarriedCasesAsMergedSoFar) {
  const auto dir = scratch("interim");
  const fs::path out = dir / "out", interim = out / "interim";
  const std::string plan = kSceneArg + " --vary lubricant.number_ratio=0,10,100" + kShort +
                           " --set run.steady_window=0.005 --set run.steady_tolerance=0.99 --set "
                           "run.steady_blocks=1 --out " +
                           shell_word(out);
  const std::string longer = plan + " --set run.after_steady=0.03";
  ASSERT_EQ(sweep(longer + " --only 0", dir / "log1.txt"), 0) << read_text(dir / "log1.txt");
  EXPECT_NE(
      read_text(dir / "log1.txt").find("the report so far: powderflow sweep --interim " + shell_word(out)),
      std::string::npos)
      << read_text(dir / "log1.txt");
  ASSERT_EQ(sweep("--interim " + shell_word(out), dir / "log1b.txt"), 0) << read_text(dir / "log1b.txt");
  // A shorter window finishes case 100 early; under the longer one it is unfinished: park it.
  ASSERT_EQ(sweep(plan + " --set run.after_steady=0.015 --only 100", dir / "log2.txt"), 0)
      << read_text(dir / "log2.txt");
  ASSERT_EQ(sweep(longer + " --park", dir / "log3.txt"), 0) << read_text(dir / "log3.txt");
  const fs::path case100 = out / kCase100, case10 = out / "case_lubricant.number_ratio=10";
  ASSERT_TRUE(fs::exists(case100 / "carry" / "checkpoint.h5"));
  // Parking records the longer plan, so the shorter run's analysis left beside it is not taken as finished.
  EXPECT_NE(read_text(case100 / "scene.ini").find("after_steady = 0.03"), std::string::npos);
  {  // so is a case carried before (no run.h5 here) that a later plan parks again
    std::string ini = read_text(case100 / "scene.ini");
    ini.replace(ini.find("after_steady = 0.03"), 19, "after_steady = 0.015");
    std::ofstream(case100 / "scene.ini") << ini;
  }
  ASSERT_EQ(sweep(longer + " --park", dir / "log3b.txt"), 0) << read_text(dir / "log3b.txt");
  EXPECT_NE(read_text(dir / "log3b.txt").find("already carried"), std::string::npos)
      << read_text(dir / "log3b.txt");
  EXPECT_NE(read_text(case100 / "scene.ini").find("after_steady = 0.03"), std::string::npos);
  ASSERT_TRUE(fs::exists(case100 / "analysis" / "summary.json"));

  ASSERT_EQ(sweep("--interim " + shell_word(out), dir / "log4.txt"), 0) << read_text(dir / "log4.txt");
  EXPECT_NE(
      read_text(dir / "log4.txt")
          .find("not in the interim report: " + case10.filename().string() + " (not started (no scene.ini))"),
      std::string::npos)
      << read_text(dir / "log4.txt");
  EXPECT_FALSE(fs::exists(out / "report.md")) << "the sweep's own report waits for every case";
  ASSERT_EQ(sweep("--status " + shell_word(out), dir / "status.txt"), 0) << read_text(dir / "status.txt");
  EXPECT_NE(read_text(dir / "status.txt").find("interim report (as the folder stood"), std::string::npos)
      << read_text(dir / "status.txt");
  const std::string md = read_text(interim / "report.md");
  EXPECT_EQ(md.rfind("# Interim sweep report:", 0), 0u) << md.substr(0, 200);
  // The run's end: the carried checkpoint's steady state + the plan's run.after_steady 0.03.
  const std::optional<double> t_steady =
      io::H5mdReader((case100 / "carry" / "checkpoint.h5").string()).steady_state_time();
  ASSERT_TRUE(t_steady.has_value());
  std::ostringstream end;
  end.precision(5);
  end << *t_steady + 0.03;
  EXPECT_NE(md.find("N_r = 100 (carried to 0.015 τ of its run's " + end.str() + " τ, 1 segment)"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("Not in this report: " + case10.filename().string()), std::string::npos) << md;
  EXPECT_NE(md.find("yes; unfinished: carried to 0.015 τ"), std::string::npos) << md;
  EXPECT_NE(md.find("N_r = 100, t = 0.015 τ"), std::string::npos) << "snapshot from the carried checkpoint";
  EXPECT_TRUE(fs::exists(interim / "figures" / "fig3_snapshot_100.png"));
  EXPECT_NE(read_text(interim / "report.html").find("data:image/png;base64,"), std::string::npos);
  // The carried case's numbers are its segment's; the finished case's its analysis's.
  fs::path segment;
  for (const auto& e : fs::directory_iterator(case100 / "carry")) {
    if (e.is_directory()) segment = e.path();
  }
  const io::Json merged = io::Json::parse(read_text(interim / kCase100 / "summary.json"), "merged");
  const io::Json parked = io::Json::parse(read_text(segment / "summary.json"), "segment");
  for (const auto& key : kComparedMeans) EXPECT_NEAR(at(merged, key), at(parked, key), 1e-12) << key[1];
  EXPECT_NE(md.find("| 0 | 24 |"), std::string::npos) << md;

  // Everything finished: the same command writes the plain report's content.
  ASSERT_EQ(sweep(longer, dir / "log5.txt"), 0) << read_text(dir / "log5.txt");
  ASSERT_EQ(sweep("--interim " + shell_word(out), dir / "log6.txt"), 0) << read_text(dir / "log6.txt");
  const std::string done = read_text(interim / "report.md");
  EXPECT_EQ(done.rfind("# Sweep report:", 0), 0u) << done.substr(0, 200);
  EXPECT_EQ(done.find("unfinished"), std::string::npos);
  EXPECT_EQ(done, read_text(out / "report.md"));

  // sweep.json keeps the scene's absolute path; from a folder above the scene the
  // report's command names it from there, so it can be copied.
  ASSERT_EQ(shell("cd " + shell_word(POWDERFLOW_SOURCE_DIR) + " && " + shell_word(POWDERFLOW_BINARY) +
                      " sweep --interim " + shell_word(out),
                  dir / "log7.txt"),
            0)
      << read_text(dir / "log7.txt");
  EXPECT_NE(read_text(interim / "report.md").find("Made by `powderflow sweep examples/demo.ini --vary"),
            std::string::npos)
      << read_text(interim / "report.md").substr(0, 600);
  EXPECT_NE(done.find("Made by `powderflow sweep " + kSceneArg + " --vary"), std::string::npos)
      << "from elsewhere the path stays absolute";
}

TEST(SweepArguments, InterimOfAFolderWithNothingAnalysedIsAClearError) {
  const auto dir = scratch("interim_bad");
  const fs::path out = dir / "out";
  ASSERT_EQ(
      sweep(kSceneArg + " --vary lubricant.number_ratio=0 --out " + shell_word(out) + kShort + " --park",
            dir / "log1.txt"),
      0)
      << read_text(dir / "log1.txt");
  EXPECT_EQ(sweep("--interim " + shell_word(out), dir / "log2.txt"), 1);
  EXPECT_NE(read_text(dir / "log2.txt").find("out: no case to report yet (none finished or carried"),
            std::string::npos)
      << read_text(dir / "log2.txt");
  EXPECT_EQ(sweep(kSceneArg + " --interim " + shell_word(out), dir / "log3.txt"), 1);
  EXPECT_NE(read_text(dir / "log3.txt").find("--interim DIR reads the plan from DIR/sweep.json"),
            std::string::npos)
      << read_text(dir / "log3.txt");
  EXPECT_EQ(sweep("--interim " + shell_word(out) + " --status " + shell_word(out), dir / "log4.txt"), 1);
  EXPECT_NE(read_text(dir / "log4.txt").find("give one of --ingest DIR, --status DIR and --interim DIR"),
            std::string::npos)
      << read_text(dir / "log4.txt");
}

// A case's wall.json that is not a record stops that case before it runs (not after
// the run, which would be lost to the failure), naming the file and what was expected.
TEST(SweepArguments, ABadWallRecordIsAClearErrorBeforeTheRun) {
  const auto dir = scratch("wall_bad");
  const fs::path out = dir / "out";
  const std::string args = kSceneArg + " --vary lubricant.number_ratio=0 --out " + shell_word(out) + kShort;
  ASSERT_EQ(sweep(args, dir / "log1.txt"), 0) << read_text(dir / "log1.txt");
  const fs::path case_dir = out / kCase0;
  fs::remove(case_dir / "run.h5");
  for (const auto& [text, expected] : std::vector<std::pair<std::string, std::string>>{
           {"{\"runs\": [", "wall.json:1: "},
           {"{\"runs\": 3}", "wall.json: expected an array \"runs\""},
           {"{\"runs\": [{\"from_time\": 0}]}", "wall.json: a run without a number \"wall_seconds\""}}) {
    std::ofstream(case_dir / "wall.json") << text;
    EXPECT_EQ(sweep(args, dir / "log2.txt"), 1) << text;
    EXPECT_NE(read_text(dir / "log2.txt").find(expected), std::string::npos) << read_text(dir / "log2.txt");
    EXPECT_FALSE(fs::exists(case_dir / "run.h5")) << "the case ran although its record is bad";
    EXPECT_EQ(read_text(case_dir / "wall.json"), text) << "the bad record is left as it was";
  }
}

// A run that ends in a stability stop after its steady state (any overlap at
// all is too much: the bulk lands on the bed at 0.3976 tau), two frames past
// its last checkpoint (checkpoints every 3 frames): the failed run is in
// wall.json once, to its last frame, and --park carries the checkpoint with a
// segment analysis that ends there, since the continuation writes those
// frames again (merge refuses overlapping segments).
// The demo with run.max_overlap=1e-9: it stops at 0.3976 tau when the bulk
// lands on the bed, two frames past its last checkpoint, after its steady state.
std::string stability_stop_plan(const std::string& duration, const fs::path& out) {
  return kSceneArg + " --vary lubricant.number_ratio=0" + kShort + " --set run.duration=" + duration +
         " --set run.max_overlap=1e-9 --set run.flush_every=3"
         " --set run.steady_window=0.005 --set run.steady_tolerance=0.99 --set run.steady_blocks=1"
         " --out " +
         shell_word(out);
}

TEST(Sweep, AStabilityStopIsRecordedAndParkedAtItsCheckpoint) {
  const auto dir = scratch("stability_stop");
  const fs::path out = dir / "out";
  const std::string plan = stability_stop_plan("1000", out);
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(sweep(plan, dir / "run.txt"), 1) << read_text(dir / "run.txt");
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_NE(read_text(dir / "run.txt").find("numerical instability"), std::string::npos)
      << read_text(dir / "run.txt");
  double last_frame = 0, checkpoint = 0;
  {
    const io::H5mdReader r((out / kCase0 / "run.h5").string());
    ASSERT_TRUE(r.steady_state_time().has_value());
    last_frame = r.times().back();
    checkpoint = r.read_checkpoint().frame.time;
    ASSERT_GT(checkpoint, *r.steady_state_time());
  }
  ASSERT_GT(last_frame, checkpoint + 0.004) << "frames past the checkpoint";
  const auto runs = [&] {
    return io::Json::parse(read_text(out / kCase0 / "wall.json"), "wall.json").find("runs")->as_array();
  };
  ASSERT_EQ(runs().size(), 1u);
  EXPECT_NE(runs()[0].find("ended")->as_string().find("failed (stability stop)"), std::string::npos);
  EXPECT_EQ(at(runs()[0], {"to_time"}), last_frame);
  EXPECT_GT(at(runs()[0], {"wall_seconds"}), 0.0);
  EXPECT_LE(at(runs()[0], {"wall_seconds"}), elapsed);
  ASSERT_EQ(sweep(plan + " --park", dir / "park.txt"), 0) << read_text(dir / "park.txt");
  EXPECT_EQ(runs().size(), 1u) << "recorded once:\n" << read_text(out / "sweep.log");
  std::size_t segments = 0;
  for (const auto& e : fs::directory_iterator(out / kCase0 / "carry")) {
    if (!fs::exists(e.path() / "summary.json")) continue;
    ++segments;
    const io::Json summary = io::Json::parse(read_text(e.path() / "summary.json"), "summary.json");
    EXPECT_NEAR(at(summary, {"window", "to_time"}), checkpoint, 1e-9)
        << "the analysis ends at the checkpoint";
  }
  EXPECT_EQ(segments, 1u);
  EXPECT_EQ(io::H5mdReader((out / kCase0 / "carry" / "checkpoint.h5").string()).times().back(), checkpoint);
}

// The same command meets a stability stop again at the same step (the engine
// is deterministic), and its park carries nothing new (the continuation stopped
// before its first checkpoint); --continue-set run.max_overlap takes the case
// past it for that command only, and the plain command then finds it finished.
TEST(Sweep, AContinueSetTakesACasePastAStabilityStop) {
  const auto dir = scratch("continue_set");
  const fs::path out = dir / "out";
  const std::string plan = stability_stop_plan("0.45", out);
  const auto failures = [&] {
    std::vector<std::string> lines;
    std::istringstream log(read_text(out / "sweep.log"));
    for (std::string line; std::getline(log, line);) {
      const auto at = line.find(": failed: ");
      if (at != std::string::npos) lines.push_back(line.substr(at));
    }
    return lines;
  };
  ASSERT_EQ(sweep(plan, dir / "run1.txt"), 1) << read_text(dir / "run1.txt");
  EXPECT_NE(read_text(dir / "run1.txt").find("--continue-set run.max_overlap=X continues the case past it"),
            std::string::npos)
      << read_text(dir / "run1.txt");
  ASSERT_EQ(sweep(plan + " --park", dir / "park1.txt"), 0) << read_text(dir / "park1.txt");
  const double carried = io::H5mdReader((out / kCase0 / "carry" / "checkpoint.h5").string()).times().back();

  ASSERT_EQ(sweep(plan, dir / "run2.txt"), 1) << read_text(dir / "run2.txt");
  ASSERT_EQ(failures().size(), 2u) << read_text(out / "sweep.log");
  EXPECT_EQ(failures()[0], failures()[1]) << "the same stop, word for word (step and particle)";
  ASSERT_EQ(sweep(plan + " --park", dir / "park2.txt"), 0) << read_text(dir / "park2.txt");
  EXPECT_NE(read_text(out / "sweep.log").find("nothing new to carry"), std::string::npos)
      << read_text(out / "sweep.log");
  EXPECT_EQ(io::H5mdReader((out / kCase0 / "carry" / "checkpoint.h5").string()).times().back(), carried);
  EXPECT_FALSE(fs::exists(out / kCase0 / "run.h5"));
  // Met a third time, the stop's park keeps the second one's renamed run.h5 beside its own.
  const auto kept_runs = [&] {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(out / kCase0))
      if (e.path().extension() == ".h5") names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  };
  const std::vector<std::string> before = kept_runs();
  ASSERT_EQ(before.size(), 2u);  // the first run's and the second's
  ASSERT_EQ(sweep(plan, dir / "run2b.txt"), 1) << read_text(dir / "run2b.txt");
  ASSERT_EQ(sweep(plan + " --park", dir / "park2b.txt"), 0) << read_text(dir / "park2b.txt");
  std::vector<std::string> added;
  for (const auto& name : kept_runs())
    if (std::find(before.begin(), before.end(), name) == before.end()) added.push_back(name);
  ASSERT_EQ(added.size(), 1u);
  ASSERT_GT(added[0].size(), 5u);
  EXPECT_EQ(added[0].substr(added[0].size() - 5), "-2.h5");
  EXPECT_NE(std::find(before.begin(), before.end(), added[0].substr(0, added[0].size() - 5) + ".h5"),
            before.end())
      << added[0] << " beside " << before[0] << ", " << before[1];

  ASSERT_EQ(sweep(plan + " --continue-set run.max_overlap=0.5", dir / "run3.txt"), 0)
      << read_text(dir / "run3.txt");
  EXPECT_NE(read_text(out / "sweep.log").find("into a new run.h5 with --continue-set run.max_overlap=0.5"),
            std::string::npos)
      << read_text(out / "sweep.log");
  EXPECT_EQ(failures().size(), 3u);
  EXPECT_NEAR(at(summary_of(out / kCase0), {"window", "to_time"}), 0.45, 1e-9);
  {
    const io::H5mdReader r((out / kCase0 / "run.h5").string());
    EXPECT_EQ(io::parse_scene(r.scene().resolved, "run.h5").max_overlap, 0.5);
  }
  const auto runs =
      io::Json::parse(read_text(out / kCase0 / "wall.json"), "wall.json").find("runs")->as_array();
  ASSERT_EQ(runs.size(), 4u);
  for (int k : {0, 1, 2}) EXPECT_EQ(runs[k].find("continue_set"), nullptr) << k;
  ASSERT_NE(runs[3].find("continue_set"), nullptr);
  EXPECT_EQ(runs[3].find("continue_set")->as_array().at(0).as_string(), "run.max_overlap=0.5");
  EXPECT_NE(read_text(out / kCase0 / "case.json").find("run.max_overlap=0.5"), std::string::npos);

  // The plan keeps run.max_overlap = 1e-9: the trajectory made with 0.5 is still this case's.
  ASSERT_EQ(sweep(plan, dir / "run4.txt"), 0) << read_text(dir / "run4.txt");
  EXPECT_NE(read_text(out / "sweep.log").find(kCase0 + ": skipped (finished"), std::string::npos)
      << read_text(out / "sweep.log");
  ASSERT_EQ(sweep("--status " + shell_word(out), dir / "status.txt"), 0) << read_text(dir / "status.txt");
  // Not kept: lengthened without it, the case continues with the plan's 1e-9 and stops again.
  ASSERT_EQ(sweep(plan + " --set run.duration=0.5", dir / "run5.txt"), 1) << read_text(dir / "run5.txt");
  EXPECT_EQ(failures().size(), 4u) << read_text(out / "sweep.log");
}

// A case that fails (here its carried checkpoint is not a trajectory) is
// logged, the other cases still run and are analysed, and the sweep exits 1
// naming the failed case: one after another and side by side.
TEST(Sweep, AFailedCaseDoesNotStopTheOthers) {
  for (const int jobs : {1, 2}) {
    const auto dir = scratch("failed_case_" + std::to_string(jobs));
    const fs::path out = dir / "out";
    fs::create_directories(out / kCase0 / "carry");
    std::ofstream(out / kCase0 / "carry" / "checkpoint.h5") << "not an HDF5 file\n";
    EXPECT_EQ(sweep(kSceneArg + " --vary lubricant.number_ratio=0,100 --out " + shell_word(out) + kShort +
                        " --jobs " + std::to_string(jobs),
                    dir / "log.txt"),
              1)
        << read_text(dir / "log.txt");
    const std::string log = read_text(out / "sweep.log");
    EXPECT_NE(log.find(kCase0 + ": failed: "), std::string::npos) << log;
    EXPECT_NE(log.find("checkpoint.h5: not an HDF5 file"), std::string::npos) << log;
    EXPECT_NE(read_text(dir / "log.txt").find("checkpoint.h5"), std::string::npos)
        << read_text(dir / "log.txt");
    EXPECT_NE(log.find(kCase100 + ": analysed"), std::string::npos) << "jobs " << jobs << ":\n" << log;
    EXPECT_TRUE(fs::exists(out / kCase100 / "analysis" / "summary.json")) << "jobs " << jobs;
  }
}

// Each (argument, message): the sweep made by args(argument) exits 1 with the
// message and creates no folder.
void expect_clear_errors(const fs::path& dir, const std::map<std::string, std::string>& cases,
                         const std::function<std::string(const std::string&)>& args) {
  for (const auto& [arg, message] : cases) {
    const fs::path out = dir / "out";
    EXPECT_EQ(sweep(args(arg) + " --out " + shell_word(out), dir / "log.txt"), 1) << arg;
    const std::string log = read_text(dir / "log.txt");
    EXPECT_NE(log.find(message), std::string::npos) << arg << ": " << log;
    EXPECT_FALSE(fs::exists(out)) << arg << ": a rejected sweep must not create its folder";
  }
}

TEST(SweepArguments, BadVaryIsAClearError) {
  const auto dir = scratch("bad");
  const std::map<std::string, std::string> cases = {
      {"lubricant.nmber_ratio=0,100", "unknown scene key 'lubricant.nmber_ratio'"},
      {"lubricant.number_ratio=0,abc", "'abc' is not a number"},
      {"lubricant.number_ratio=0,,100", "'' is not a number"},
      {"lubricant.number_ratio=0,100,", "expected a comma-separated list"},
      {"lubricant.number_ratio", "expected key=v1,v2"},
      {"lubricant.number_ratio=0,100,0", "value 0 given twice"},
      {"lubricant.number_ratio=-5", "lubricant.number_ratio"},  // the scene's own validation
      {"lubricant.number_ratio=0 --jobs 0", "--jobs must be >= 1, got 0"},
  };
  expect_clear_errors(dir, cases, [](const std::string& vary) { return kSceneArg + " --vary " + vary; });
}

TEST(SweepArguments, StatusOfAFolderWithoutAPlanIsAClearError) {
  const auto dir = scratch("status_bad");
  EXPECT_EQ(sweep("--status " + shell_word(dir / "none"), dir / "log1.txt"), 1);
  EXPECT_NE(read_text(dir / "log1.txt").find("none/sweep.json: not found (not a powderflow sweep folder?)"),
            std::string::npos)
      << read_text(dir / "log1.txt");
  EXPECT_EQ(sweep(kSceneArg + " --status " + shell_word(dir), dir / "log2.txt"), 1);
  EXPECT_NE(read_text(dir / "log2.txt").find("--status DIR reads the plan from DIR/sweep.json"),
            std::string::npos)
      << read_text(dir / "log2.txt");
}

TEST(SweepArguments, BadOnlyIsAClearError) {
  const auto dir = scratch("bad_only");
  const std::map<std::string, std::string> cases = {
      {"50", "--only: 50 is not a value of --vary lubricant.number_ratio=0,100"},
      {"100,x", "--only lubricant.number_ratio: 'x' is not a number"},
      {"100,100", "value 100 given twice"},
      {"100 --park", "--only selects cases to run: it does not go with --ingest, --park or --liggghts"},
  };
  expect_clear_errors(dir, cases, [](const std::string& only) {
    return kSceneArg + " --vary lubricant.number_ratio=0,100 --only " + only;
  });
}

TEST(SweepArguments, BadContinueSetIsAClearError) {
  const auto dir = scratch("bad_continue_set");
  const std::map<std::string, std::string> cases = {
      {"run.time_step=2e-5",
       "--continue-set run.time_step=2e-5: expected KEY=VALUE with KEY run.max_overlap or run.check_every"},
      {"run.max_overlap", "--continue-set run.max_overlap: expected KEY=VALUE"},
      {"run.duration=2", "--continue-set run.duration=2: expected KEY=VALUE"},  // a length is the plan's
      {"run.max_overlap=0", "run.max_overlap"},                                 // the scene's own validation
      {"run.check_every=0.5", "run.check_every"},
      {"run.max_overlap=0.3 --park", "--continue-set applies to the cases a sweep continues"},
  };
  expect_clear_errors(dir, cases, [](const std::string& item) {
    return kSceneArg + " --vary lubricant.number_ratio=0 --continue-set " + item;
  });
}

// --only runs the named cases of the plan and leaves the others as they are;
// the report waits for every case, and the plain command then runs the rest.
TEST(Sweep, OnlyRunsTheNamedCasesAndTheReportWaitsForTheRest) {
  const auto dir = scratch("only");
  const fs::path out = dir / "out";
  const std::string args =
      kSceneArg + " --vary lubricant.number_ratio=0,100 --out " + shell_word(out) + kShort;
  ASSERT_EQ(sweep(args + " --only 1e2", dir / "log1.txt"), 0) << read_text(dir / "log1.txt");
  EXPECT_TRUE(fs::exists(out / kCase100 / "analysis" / "summary.json"));
  EXPECT_FALSE(fs::exists(out / kCase0 / "run.h5"));
  EXPECT_FALSE(fs::exists(out / "report.md"));
  EXPECT_NE(read_text(dir / "log1.txt").find("no report yet: lubricant.number_ratio = 0 not finished"),
            std::string::npos)
      << read_text(dir / "log1.txt");

  ASSERT_EQ(sweep(args, dir / "log2.txt"), 0) << read_text(dir / "log2.txt");
  const std::string log = read_text(out / "sweep.log");
  EXPECT_NE(log.find(kCase100 + ": skipped"), std::string::npos) << log;
  EXPECT_NE(log.find(kCase0 + ": analysed"), std::string::npos) << log;
  EXPECT_TRUE(fs::exists(out / "report.md"));
}

// A value added to a finished sweep's --vary joins it: the old case is
// skipped, the new one runs, and the report gains it. Dropping a planned value
// is another sweep.
TEST(Sweep, AnAddedValueJoinsAFinishedSweep) {
  const auto dir = scratch("added");
  const fs::path out = dir / "out";
  const std::string base = kSceneArg + " --out " + shell_word(out) + kShort;
  ASSERT_EQ(sweep(base + " --vary lubricant.number_ratio=0", dir / "log1.txt"), 0)
      << read_text(dir / "log1.txt");
  ASSERT_TRUE(fs::exists(out / "report.md"));
  EXPECT_EQ(read_text(out / "report.md").find("fig3_snapshot_100.png"), std::string::npos);

  ASSERT_EQ(sweep(base + " --vary lubricant.number_ratio=0,100", dir / "log2.txt"), 0)
      << read_text(dir / "log2.txt");
  const std::string log = read_text(dir / "log2.txt");
  EXPECT_NE(log.find("plan: lubricant.number_ratio = 100 added to the sweep"), std::string::npos) << log;
  EXPECT_NE(log.find(kCase0 + ": skipped"), std::string::npos) << log;
  EXPECT_NE(log.find(kCase100 + ": running"), std::string::npos) << log;
  EXPECT_NE(read_text(out / "report.md").find("fig3_snapshot_100.png"), std::string::npos);
  EXPECT_NE(read_text(out / "sweep.json").find("\"100\""), std::string::npos);

  EXPECT_EQ(sweep(base + " --vary lubricant.number_ratio=100", dir / "log3.txt"), 1);
  EXPECT_NE(read_text(dir / "log3.txt").find("holds another sweep"), std::string::npos)
      << read_text(dir / "log3.txt");
  EXPECT_NE(read_text(out / "sweep.json").find("\"0\""), std::string::npos)
      << "a refused plan leaves the folder's";
}

TEST(SweepArguments, BadWithIsAClearError) {
  const auto dir = scratch("bad_with");
  const std::string vary = " --vary cohesion.bulk-lubricant=1000,2000";
  const std::map<std::string, std::string> cases = {
      {"cohesion.lubricant-bed=10", "1 values, expected one per --vary value (2)"},
      {"cohesion.lubricant-bed=10,20,30", "3 values, expected one per --vary value (2)"},
      {"cohesion.bulk-lubricant=10,20", "--with cohesion.bulk-lubricant: the key is already varied"},
      {"cohesion.lubricant-bd=10,20", "--with: unknown scene key 'cohesion.lubricant-bd'"},
      {"cohesion.lubricant-bed=10,x", "--with cohesion.lubricant-bed: 'x' is not a number"},
      {"cohesion.lubricant-bed=10,-20", "lubricant-bed"},  // the scene's own validation
  };
  expect_clear_errors(dir, cases,
                      [&](const std::string& with) { return kSceneArg + vary + " --with " + with; });
}

// --with: a second key follows the varied one case by case (values may
// repeat); the plan, the report's command line and a rerun all know it.
TEST(Sweep, WithSetsItsKeyAlongsideTheVariedOne) {
  const auto dir = scratch("with");
  const fs::path out = dir / "out";
  const std::string args = kSceneArg +
                           " --vary cohesion.bulk-lubricant=1000,2000 --with cohesion.lubricant-bed=10,10" +
                           " --with lubricant.heaviness=2.4,3 --out " + shell_word(out) + kShort;
  ASSERT_EQ(sweep(args, dir / "log1.txt"), 0) << read_text(dir / "log1.txt");
  const std::map<std::string, std::vector<std::string>> expected = {
      {"case_cohesion.bulk-lubricant=1000", {"bulk-lubricant = 1000\n", "lubricant-bed = 10\n", "heaviness = 2.4\n"}},
      {"case_cohesion.bulk-lubricant=2000", {"bulk-lubricant = 2000\n", "lubricant-bed = 10\n", "heaviness = 3\n"}},
  };
  for (const auto& [name, lines] : expected) {
    const std::string scene = read_text(out / name / "scene.ini");
    for (const auto& line : lines) EXPECT_NE(scene.find(line), std::string::npos) << name << " lacks " << line;
  }
  EXPECT_NE(read_text(out / "report.md").find("--with cohesion.lubricant-bed=10,10 --with lubricant.heaviness=2.4,3"),
            std::string::npos);
  // The same command skips both cases; other --with values are another sweep.
  ASSERT_EQ(sweep(args, dir / "log2.txt"), 0) << read_text(dir / "log2.txt");
  EXPECT_EQ(read_text(dir / "log2.txt").find("running"), std::string::npos) << read_text(dir / "log2.txt");
  std::string other = args;
  other.replace(other.find("lubricant-bed=10,10"), 19, "lubricant-bed=10,20");
  EXPECT_EQ(sweep(other, dir / "log3.txt"), 1);
  EXPECT_NE(read_text(dir / "log3.txt").find("holds another sweep"), std::string::npos) << read_text(dir / "log3.txt");
}

// The coverage table gains a column for what fell out of the chute only when
// something did (bed.drain_depth, a bed without its backing wall). A tiny case
// cannot drain in test time, so a finished case's summary is given a count:
// the sweep skips its run and rebuilds the report from the summaries.
TEST(Sweep, FallenLubricantGetsAColumnOnlyWhenSomethingFell) {
  const auto dir = scratch("fallen");
  const fs::path out = dir / "out";
  const std::string args = kSceneArg +
                           " --vary lubricant.number_ratio=0,10 --set bed.backing_wall=false --out " +
                           shell_word(out) + kShort;
  ASSERT_EQ(sweep(args, dir / "log1.txt"), 0) << read_text(dir / "log1.txt");
  const std::string case10 = "case_lubricant.number_ratio=10";
  EXPECT_EQ(at(summary_of(out / case10), {"fallen", "mean"}), 0.0);
  EXPECT_EQ(read_text(out / "report.md").find("fallen out of the chute"), std::string::npos);

  io::Json summary = summary_of(out / case10);
  summary["fallen"]["mean"] = io::Json(7.0);
  summary["fallen"]["std_error"] = io::Json(1.0);
  std::ofstream(out / case10 / "analysis" / "summary.json") << summary.dump();
  ASSERT_EQ(sweep(args, dir / "log2.txt"), 0) << read_text(dir / "log2.txt");
  EXPECT_EQ(read_text(dir / "log2.txt").find("running"), std::string::npos) << read_text(dir / "log2.txt");
  const std::string md = read_text(out / "report.md");
  const auto header = md.find("| fallen out of the chute |");
  ASSERT_NE(header, std::string::npos) << md;
  const auto row = md.find("\n| 10 |", header);
  ASSERT_NE(row, std::string::npos) << md.substr(header, 1000);
  const std::string line = md.substr(row + 1, md.find('\n', row + 1) - row - 1);
  // The instants still say nothing fell: the N_r left in the chute is the scene's.
  EXPECT_TRUE(line.ends_with("| 7 ± 1 | 10 → 10 |")) << line;
}

// Rewrites the `column` of an instants.csv so it ramps linearly from `first`
// at its first row to `last` at its last; its first `blank` rows are then
// emptied (a column that starts late).
void ramp_column(const fs::path& instants, const std::string& column, double first, double last,
                 std::size_t blank = 0) {
  std::istringstream text(read_text(instants));
  std::string header, line, cell;
  std::getline(text, header);
  std::vector<std::string> names;
  for (std::istringstream h(header); std::getline(h, cell, ',');) names.push_back(cell);
  const auto col = static_cast<std::size_t>(std::find(names.begin(), names.end(), column) - names.begin());
  ASSERT_LT(col, names.size()) << instants << " has no column " << column;
  std::vector<std::vector<std::string>> rows;
  while (std::getline(text, line)) {
    rows.emplace_back();
    for (std::istringstream r(line); std::getline(r, cell, ',');) rows.back().push_back(cell);
  }
  ASSERT_GE(rows.size(), 2u);
  std::ofstream out(instants);
  out << header << "\n";
  for (std::size_t k = 0; k < rows.size(); ++k) {
    rows[k].at(col) =
        k < blank ? "" : std::to_string(first + (last - first) * static_cast<double>(k) / (rows.size() - 1));
    for (std::size_t c = 0; c < rows[k].size(); ++c) out << (c ? "," : "") << rows[k][c];
    out << "\n";
  }
}

// A case that loses more than 5 % of its lubricant over its window is named
// "Draining" with the N_r it keeps (lubricant minus fallen, per bulk particle,
// at the window's start and end), and Fig. 2 shows it there too; a smaller
// loss only fills the coverage table's column. The demo's N_r = 10 case holds
// 24 bulk and 240 lubricant particles.
TEST(Sweep, ADrainingCaseIsNamedWithTheNumberRatioItKeeps) {
  const auto dir = scratch("draining");
  const fs::path out = dir / "out";
  const std::string args = two_dense_cases(out) + " --set bed.backing_wall=false";
  ASSERT_EQ(sweep(args, dir / "log1.txt"), 0) << read_text(dir / "log1.txt");
  const std::string case10 = "case_lubricant.number_ratio=10";
  const fs::path instants = out / case10 / "analysis" / "instants.csv";
  io::Json summary = summary_of(out / case10);
  summary["fallen"]["mean"] = io::Json(24.0);
  std::ofstream(out / case10 / "analysis" / "summary.json") << summary.dump();

  const auto coverage_row = [&](const std::string& md) {
    const auto header = md.find("| N_r left in the chute (window start → end) |");
    if (header == std::string::npos) return std::string();
    const auto row = md.find("\n| 10 |", header);
    return row == std::string::npos ? std::string() : md.substr(row + 1, md.find('\n', row + 1) - row - 1);
  };
  // 48 of 240 gone over the window: 20 %, N_r 10 -> 8.
  ramp_column(instants, "fallen", 0, 48);
  ASSERT_EQ(sweep(args, dir / "log2.txt"), 0) << read_text(dir / "log2.txt");
  std::string md = read_text(out / "report.md");
  EXPECT_TRUE(coverage_row(md).ends_with("| 10 → 8 |")) << coverage_row(md) << "\n" << md;
  EXPECT_NE(md.find("**Draining:** N_r = 10 loses 20 % of its lubricant over its window (48 particles, "),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("N_r left in the chute 10 → 8)"), std::string::npos) << md;
  EXPECT_NE(md.find("also shown at the N_r left in the chute"), std::string::npos) << md;

  // 9 of 240 (3.75 %): below the threshold, so only the column says it.
  ramp_column(instants, "fallen", 0, 9);
  ASSERT_EQ(sweep(args, dir / "log3.txt"), 0) << read_text(dir / "log3.txt");
  md = read_text(out / "report.md");
  EXPECT_TRUE(coverage_row(md).ends_with("| 10 → 9.62 |")) << coverage_row(md);
  EXPECT_EQ(md.find("**Draining:**"), std::string::npos) << md;
  EXPECT_EQ(md.find("also shown at the N_r left in the chute"), std::string::npos);
  EXPECT_EQ(md.find("**Recycled:**"), std::string::npos) << "bed.drain = leave";
}

// With bed.drain = recycle the analysis carries the trajectory's count of
// drain-plane crossings into instants.csv, and the report says how many
// re-entered over the window. A tiny case cannot drain in test time, so the
// column is ramped (0 -> 60 of 240) and the report rebuilt.
TEST(Sweep, ARecyclingCaseSaysHowMuchPassedThroughTheBed) {
  const auto dir = scratch("recycled");
  const fs::path out = dir / "out";
  const std::string args = two_dense_cases(out) + " --set bed.backing_wall=false --set bed.drain=recycle";
  ASSERT_EQ(sweep(args, dir / "log1.txt"), 0) << read_text(dir / "log1.txt");
  const fs::path instants = out / "case_lubricant.number_ratio=10" / "analysis" / "instants.csv";
  ASSERT_NE(read_text(instants).find("drain_crossings"), std::string::npos) << "a column from the trajectory";
  EXPECT_EQ(read_text(out / "report.md").find("**Recycled:**"), std::string::npos) << "nothing crossed";

  ramp_column(instants, "drain_crossings", 0, 60);
  ASSERT_EQ(sweep(args, dir / "log2.txt"), 0) << read_text(dir / "log2.txt");
  std::string md = read_text(out / "report.md");
  EXPECT_NE(md.find("**Recycled:** N_r = 10 returns 60 particles over its window ("), std::string::npos)
      << md;
  EXPECT_NE(md.find(" per τ, 25 % of its lubricant)"), std::string::npos) << md;
  EXPECT_EQ(md.find("**Draining:**"), std::string::npos) << "nothing is lost";

  // A count that covers only part of the window (older segments merged in) is not quoted.
  ramp_column(instants, "drain_crossings", 0, 60, 1);
  ASSERT_EQ(sweep(args, dir / "log3.txt"), 0) << read_text(dir / "log3.txt");
  md = read_text(out / "report.md");
  EXPECT_EQ(md.find("**Recycled:**"), std::string::npos) << md;
}

// --liggghts: decks settled in our engine, run by LIGGGHTS under mpirun
// (run_all.sh) and through the Slurm array script with srun standing in for
// mpirun, then ingested into the same report.
TEST(SweepLiggghts, DecksRunUnderMpirunAndIngestIntoTheReport) {
  if (std::system("command -v liggghts > /dev/null && command -v mpirun > /dev/null") != 0) {
    GTEST_SKIP()
        << "liggghts or mpirun not installed (apt-get install --no-install-recommends liggghts openmpi-bin)";
  }
  const auto dir = scratch("liggghts");
  const fs::path exported = dir / "exported", out = dir / "out";
  // 300 steps of flow, a dump every 50.
  const std::string tiny =
      " --set fill.settle_time=0.01 --set run.duration=0.003 --set run.output_interval=0.0005";
  // Exported from a scene file that is gone by the time the folder comes back
  // (under another name) to be ingested: the cases carry their own scene.ini.
  const fs::path scene = dir / "demo.ini";
  fs::copy_file(kScene, scene);
  ASSERT_EQ(sweep(shell_word(scene) + " --vary lubricant.number_ratio=0,10 --out " + shell_word(exported) +
                      " --liggghts" + tiny,
                  dir / "export.txt"),
            0)
      << read_text(dir / "export.txt");
  fs::remove(scene);
  fs::rename(exported, out);
  const std::string slurm = read_text(out / "slurm_array.sh");
  EXPECT_NE(slurm.find("#SBATCH --array=0-1\n"), std::string::npos) << slurm;
  EXPECT_NE(slurm.find("srun liggghts -in in.scene"), std::string::npos);
  for (const auto& c : {"case_lubricant.number_ratio=0", "case_lubricant.number_ratio=10"}) {
    EXPECT_TRUE(fs::exists(out / c / "in.scene")) << c;
    EXPECT_TRUE(fs::exists(out / c / "data.scene")) << c;
  }

  const std::string mpirun = "mpirun --allow-run-as-root --oversubscribe";
  ASSERT_EQ(shell("MPIRUN='" + mpirun + "' NP=2 sh " + shell_word(out / "run_all.sh"), dir / "run_all.txt"),
            0)
      << read_text(dir / "run_all.txt");
  // The array script, task 1, with a stand-in srun.
  fs::create_directories(dir / "bin");
  std::ofstream(dir / "bin" / "srun") << "#!/bin/sh\nexec " << mpirun << " -np 2 \"$@\"\n";
  fs::permissions(dir / "bin" / "srun", fs::perms::owner_all);
  const auto before = fs::last_write_time(out / "case_lubricant.number_ratio=10" / "dump.scene");
  ASSERT_EQ(shell("PATH=" + shell_word(dir / "bin") + ":$PATH SLURM_ARRAY_TASK_ID=1 SLURM_SUBMIT_DIR=" +
                      shell_word(out) + " bash " + shell_word(out / "slurm_array.sh"),
                  dir / "slurm.txt"),
            0)
      << read_text(dir / "slurm.txt");
  EXPECT_NE(fs::last_write_time(out / "case_lubricant.number_ratio=10" / "dump.scene"), before);

  ASSERT_EQ(sweep("--ingest " + shell_word(out), dir / "ingest.txt"), 0) << read_text(dir / "ingest.txt");
  const std::string md = read_text(out / "report.md");
  for (const char* section : {"## Fig. 2", "## Fig. 3", "## Fig. 4", "## Comparison with the paper",
                              "LIGGGHTS (exported decks, dumps ingested)"}) {
    EXPECT_NE(md.find(section), std::string::npos) << section;
  }
  // The same tiny case in our engine: from the same settled state, 0.003 tau
  // later the two engines must agree on the flow rate and the coating.
  const fs::path ours = dir / "ours";
  ASSERT_EQ(sweep(kSceneArg + " --vary lubricant.number_ratio=0,10 --out " + shell_word(ours) + tiny,
                  dir / "ours.txt"),
            0)
      << read_text(dir / "ours.txt");
  for (const auto& c : {"case_lubricant.number_ratio=0", "case_lubricant.number_ratio=10"}) {
    const io::Json a = summary_of(out / c), b = summary_of(ours / c);
    EXPECT_EQ(at(a, {"instants"}), at(b, {"instants"})) << c;
    EXPECT_NEAR(at(a, {"flow", "flow_rate_bulk", "mean"}), at(b, {"flow", "flow_rate_bulk", "mean"}),
                0.02 * std::abs(at(b, {"flow", "flow_rate_bulk", "mean"})))
        << c;
    EXPECT_NEAR(at(a, {"coverage", "mean", "mean"}), at(b, {"coverage", "mean", "mean"}), 0.01) << c;
  }
}

}  // namespace
}  // namespace powderflow
