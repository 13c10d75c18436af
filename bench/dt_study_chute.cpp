// Speed against accuracy, chute part: from one settled state, the flow is run
// with increasing time steps (and, separately, softer particles: Young's
// modulus and cohesion scaled together) and each run's CPU time per simulated
// tau (one thread: CPU time is what a shared machine cannot inflate), mean bulk flow rate <Q_p> and mean
// bulk-lubricant contact count <n_pl> are compared with the smallest step's. Runs that blow up stop with the
// engine's stability error and are marked unstable.
//   bench_dt_study_chute [--start RUN.h5] [--twin] [--scales 1,0.1,0.01] [--dt-max DT]
//                        SCENE.ini OUT_DIR FLOW_TAU [key=value ...]
//   bench_dt_study_chute --chart OUT_DIR     (charts again from OUT_DIR/dt_chute.csv)
// --start: every run starts from the last checkpoint of RUN.h5 (a steady flow)
// instead of a settled fill; --twin: one more run at 1.000001 x the reference
// step, whose deviation is the realisation spread (rows "twin"; --twin-only:
// that run alone); rows are appended to an existing OUT_DIR/dt_chute.csv.
// OUT_DIR/dt_deep_contacts.csv: per run, the deepest overlap and how often per
// tau the deepest overlap rose above 0.05, 0.1 and 0.2 of the smaller radius
// (with run.max_overlap=0.9 a run counts them instead of stopping at 0.2).
// Unstable steps are marked on the deviation chart at zero deviation.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "analysis/averaging/block_average.h"
#include "analysis/contacts/contacts.h"
#include "analysis/flow/flow.h"
#include "analysis/packing/packing.h"
#include "analysis/profiles/profiles.h"
#include "io/h5md_reader.h"
#include "io/scene.h"
#include "sim/engine.h"
#include "sim/scene_builder.h"
#include "viz/chart.h"

namespace pf = powderflow;

namespace {

struct Sample {
  double flow_rate, n_pl;
};

// Overlap depths (fractions of the smaller radius) whose onsets are counted.
constexpr double kDeepThresholds[] = {0.05, 0.1, 0.2};

struct Outcome {
  bool unstable = false;
  std::string error;
  double cpu_per_tau = NAN;
  double q = NAN, q_err = NAN, n_pl = NAN, n_pl_err = NAN;
  // Over the whole run (to the stop, if unstable): the deepest overlap of any
  // step and, per threshold, the steps on which the deepest overlap rose above
  // it (one per hard impact or squeeze, unless two overlap in time).
  double deepest = 0.0;
  long deep_onsets[std::size(kDeepThresholds)] = {};
  double tau_run = 0.0;
};

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

Sample measure(const pf::io::Frame& frame) {
  const double base = pf::analysis::bed_top(frame);
  double z_top = base;
  for (std::size_t i = 0; i < frame.particles.size(); ++i) z_top = std::max(z_top, frame.particles.z[i] + 1.0);
  const auto grid = pf::analysis::make_slab_grid(base - 1.0, z_top, 0.1);
  const auto packing = pf::analysis::compute_packing(frame, grid);
  const auto velocity = pf::analysis::compute_velocity_profile(frame, grid);
  const auto flow = pf::analysis::compute_flow(packing, velocity, base, frame.box.length(1), {});
  pf::analysis::ContactParams cp;
  cp.gap_tolerances = {0.0};
  const auto contacts = pf::analysis::compute_contacts(frame, cp);
  return {flow.flow_rate, static_cast<double>(contacts.n(pf::io::kBulk, pf::io::kLubricant))};
}

Outcome run_flow(const pf::io::Scene& scene, const pf::io::Frame& start, double flow_tau) {
  Outcome out;
  try {
    pf::sim::Engine engine(scene, start);
    engine.start_flow();
    const long steps = std::lround(flow_tau / scene.time_step);
    const long sample_every = std::max(1L, std::lround(0.02 / scene.time_step));
    pf::analysis::BlockAverager q, n;
    const double t0 = cpu_seconds();
    double analysis_seconds = 0;
    double previous = engine.deepest_overlap();
    for (long s = 1; s <= steps; ++s) {
      engine.step();
      const double d = engine.deepest_overlap();
      out.deepest = std::max(out.deepest, d);
      for (std::size_t k = 0; k < std::size(kDeepThresholds); ++k)
        out.deep_onsets[k] += d > kDeepThresholds[k] && previous <= kDeepThresholds[k];
      previous = d;
      out.tau_run = static_cast<double>(s) * scene.time_step;
      if (s % sample_every == 0 && s > steps / 2) {  // second half: past the restart transient
        const double a0 = cpu_seconds();
        const Sample smp = measure(engine.frame());
        analysis_seconds += cpu_seconds() - a0;
        q.add(smp.flow_rate);
        n.add(smp.n_pl);
      }
    }
    out.cpu_per_tau = (cpu_seconds() - t0 - analysis_seconds) / flow_tau;
    const auto bq = q.estimate();
    const auto bn = n.estimate();
    out.q = bq.mean;
    out.q_err = bq.std_error;
    out.n_pl = bn.mean;
    out.n_pl_err = bn.std_error;
  } catch (const pf::sim::StabilityError& e) {
    out.unstable = true;
    out.error = e.what();
  }
  return out;
}

// (a) CPU time per tau and (c) deviations from the smallest step, per
// stiffness, from the CSV the runs wrote.
void draw_charts(const std::filesystem::path& out_dir) {
  std::ifstream in(out_dir / "dt_chute.csv");
  if (!in) throw std::runtime_error((out_dir / "dt_chute.csv").string() + ": cannot read");
  struct Run {
    double dt;
    Outcome r;
    std::string status;  // ok, twin, unstable
  };
  std::map<double, std::vector<Run>> results;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::vector<std::string> cell;
    for (std::string c; std::getline(row, c, ',');) cell.push_back(c);
    if (cell.size() != 9) throw std::runtime_error("dt_chute.csv: expected 9 columns in: " + line);
    Outcome r;
    r.cpu_per_tau = std::stod(cell[3]);
    r.q = std::stod(cell[4]);
    r.q_err = std::stod(cell[5]);
    r.n_pl = std::stod(cell[6]);
    r.n_pl_err = std::stod(cell[7]);
    r.unstable = cell[8] == "unstable";
    results[std::stod(cell[0])].push_back({std::stod(cell[2]), r, cell[8]});
  }
  pf::viz::Chart cost{.title = "CPU time per simulated tau (one thread)", .x_label = "log10 time step (tau)",
                      .y_label = "log10 CPU seconds per tau"};
  pf::viz::Chart dev{.x_label = "log10 time step (tau)", .y_label = "relative deviation"};
  // Every deviation is from the stiffest scale's smallest step (the paper's
  // physics): softening and the step both show against the same reference.
  for (auto& [scale, runs] : results) {
    std::stable_sort(runs.begin(), runs.end(), [](const Run& a, const Run& b) { return a.dt < b.dt; });
  }
  const auto& stiffest = results.rbegin()->second;
  const auto ref_it = std::find_if(stiffest.begin(), stiffest.end(), [](const Run& r) { return r.status == "ok"; });
  if (ref_it == stiffest.end()) throw std::runtime_error("dt_chute.csv: no stable run at the stiffest scale");
  const Outcome ref = ref_it->r;
  char ref_text[96];
  std::snprintf(ref_text, sizeof ref_text, "Deviation from Y x %g, dt = %.3g (error bars: block standard error)",
                results.rbegin()->first, ref_it->dt);
  dev.title = ref_text;
  for (auto it = results.rbegin(); it != results.rend(); ++it) {
    const auto& runs = it->second;
    char label[64];
    std::snprintf(label, sizeof label, "Y x %g", it->first);
    pf::viz::Series c{.label = label}, dq{.label = std::string(label) + " Q_p"},
        dn{.label = std::string(label) + " n_pl"},
        twin{.label = std::string(label) + " twin (realisation spread)", .style = pf::viz::SeriesStyle::kPoints},
        bad{.label = std::string(label) + " unstable", .style = pf::viz::SeriesStyle::kPoints};
    auto deviation = [](pf::viz::Series& s, double dt, double v, double err, double v0, double err0) {
      s.x.push_back(std::log10(dt));
      s.y.push_back(v / v0 - 1);
      s.yerr.push_back(std::hypot(err / v0, err0 / v0));
    };
    for (const Run& run : runs) {
      const Outcome& r = run.r;
      if (run.status == "unstable") {
        bad.x.push_back(std::log10(run.dt));
        bad.y.push_back(0.0);
      } else if (run.status == "twin") {
        deviation(twin, run.dt, r.q, r.q_err, ref.q, ref.q_err);
        if (ref.n_pl > 0) deviation(twin, run.dt, r.n_pl, r.n_pl_err, ref.n_pl, ref.n_pl_err);
      } else {
        c.x.push_back(std::log10(run.dt));
        c.y.push_back(std::log10(r.cpu_per_tau));
        deviation(dq, run.dt, r.q, r.q_err, ref.q, ref.q_err);
        deviation(dn, run.dt, r.n_pl, r.n_pl_err, ref.n_pl, ref.n_pl_err);
      }
    }
    cost.series.push_back(c);
    dev.series.push_back(dq);
    if (ref.n_pl > 0) dev.series.push_back(dn);
    if (!twin.x.empty()) dev.series.push_back(twin);
    if (!bad.x.empty()) dev.series.push_back(bad);
  }
  pf::viz::write_chart_png(cost, out_dir / "dt_chute_cost.png");
  pf::viz::write_chart_png(dev, out_dir / "dt_chute_deviation.png");
}

std::string exact(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

// The start of the flow runs for one stiffness: the last checkpoint of a
// trajectory (a steady flow), or the scene built and settled at the engine's
// stable step for that stiffness.
pf::io::Frame flow_start(const std::string& scene_path, const std::vector<std::string>& overrides,
                         const std::string& start_run, double scale) {
  if (!start_run.empty()) {
    const pf::io::H5mdReader reader(start_run);
    std::cerr << "scale " << scale << ": starting from the last checkpoint of " << start_run << "\n";
    return reader.read_checkpoint().frame;
  }
  pf::io::Scene settle_scene = pf::io::read_scene(scene_path, overrides);
  const pf::io::Frame built = pf::sim::build_chute(settle_scene);
  double stable_dt;
  {
    pf::sim::Engine probe(settle_scene, built);
    stable_dt = probe.timestep_report().stable_dt;
  }
  // Settle at the stable estimate rounded down to two significant digits.
  const double magnitude = std::pow(10.0, std::floor(std::log10(stable_dt)) - 1);
  const double settle_dt = std::floor(stable_dt / magnitude) * magnitude;
  auto o = overrides;
  o.push_back("run.time_step=" + exact(settle_dt));
  settle_scene = pf::io::read_scene(scene_path, o);
  pf::sim::Engine settler(settle_scene, built);
  settler.set_side_walls(true);
  const long settle_steps = std::lround(settle_scene.settle_time / settle_dt);
  for (long s = 0; s < settle_steps; ++s) settler.step();
  settler.start_flow();
  std::cerr << "scale " << scale << ": settled " << settle_steps << " steps at dt " << settle_scene.time_step << "\n";
  return settler.frame();
}

int usage() {
  std::cerr << "usage: bench_dt_study_chute [--start RUN.h5] [--twin | --twin-only] [--scales 1,0.1,0.01] [--dt-max DT]\n"
               "                            SCENE.ini OUT_DIR FLOW_TAU [key=value ...]\n"
               "       bench_dt_study_chute --chart OUT_DIR\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::string(argv[1]) == "--chart") {
    draw_charts(argv[2]);
    return 0;
  }
  std::string start_run;
  bool twin = false, twin_only = false;
  double dt_max = 0.05;
  std::vector<double> scales = {1.0, 0.1, 0.01};
  int k = 1;
  for (; k < argc && std::string(argv[k]).rfind("--", 0) == 0; ++k) {
    const std::string opt = argv[k];
    if (opt == "--twin") {
      twin = true;
    } else if (opt == "--twin-only") {
      twin = twin_only = true;
    } else if (k + 1 < argc && opt == "--start") {
      start_run = argv[++k];
    } else if (k + 1 < argc && opt == "--dt-max") {
      dt_max = std::stod(argv[++k]);
    } else if (k + 1 < argc && opt == "--scales") {
      scales.clear();
      std::stringstream list(argv[++k]);
      for (std::string v; std::getline(list, v, ',');) scales.push_back(std::stod(v));
    } else {
      return usage();
    }
  }
  if (argc - k < 3) return usage();
  omp_set_num_threads(1);  // CPU time per tau = wall time on an idle core
  const std::string scene_path = argv[k];
  const std::filesystem::path out_dir = argv[k + 1];
  const double flow_tau = std::stod(argv[k + 2]);
  std::filesystem::create_directories(out_dir);
  const std::vector<std::string> base_overrides(argv + k + 3, argv + argc);
  const pf::io::Scene base = pf::io::read_scene(scene_path, base_overrides);
  const bool append = std::filesystem::exists(out_dir / "dt_chute.csv");
  std::ofstream csv(out_dir / "dt_chute.csv", std::ios::app);
  if (!append) csv << "stiffness_scale,youngs_modulus,dt,cpu_s_per_tau,flow_rate,flow_rate_err,n_pl,n_pl_err,status\n";
  // How deep the contacts go at each step (run.max_overlap stops the run at its value: raise it to count).
  const bool deep_append = std::filesystem::exists(out_dir / "dt_deep_contacts.csv");
  std::ofstream deep_csv(out_dir / "dt_deep_contacts.csv", std::ios::app);
  if (!deep_append) {
    deep_csv << "stiffness_scale,dt,tau_run,deepest";
    for (const double t : kDeepThresholds) deep_csv << ",onsets_per_tau_above_" << t;
    deep_csv << ",status\n";
  }

  for (const double scale : scales) {
    std::vector<std::string> overrides = base_overrides;
    overrides.push_back("contact.youngs_modulus=" + exact(base.youngs_modulus * scale));
    for (const char* pair : {"bulk-lubricant", "lubricant-bed"}) {
      overrides.push_back(std::string("cohesion.") + pair + "=" +
                          exact(base.pair[pf::io::kBulk][pf::io::kLubricant].cohesion * scale));
    }
    const pf::io::Frame start = flow_start(scene_path, overrides, start_run, scale);
    // The reference step scales with the Hertz contact time, Y^(-2/5). The twin
    // differs from it by 1e-6: its deviation is the spread between two
    // realisations of the same physics, the floor any other step is judged by.
    const double dt_ref = 1e-5 * std::pow(scale, -0.4);
    std::vector<std::pair<double, std::string>> steps;
    for (double dt = dt_ref; dt <= dt_max * (1 + 1e-9) && !twin_only; dt *= 2) {
      steps.push_back({dt, "ok"});
      if (twin && dt == dt_ref) steps.push_back({dt_ref * (1 + 1e-6), "twin"});
    }
    if (twin_only) steps.push_back({dt_ref * (1 + 1e-6), "twin"});
    for (const auto& [dt, label] : steps) {
      auto od = overrides;
      od.push_back("run.time_step=" + exact(dt));
      const pf::io::Scene scene = pf::io::read_scene(scene_path, od);
      const Outcome r = run_flow(scene, start, flow_tau);
      char row[320];
      std::snprintf(row, sizeof row, "%g,%g,%.9g,%.4g,%.5g,%.3g,%.5g,%.3g,%s\n", scale, scene.youngs_modulus,
                    scene.time_step, r.cpu_per_tau, r.q, r.q_err, r.n_pl, r.n_pl_err,
                    r.unstable ? "unstable" : label.c_str());
      csv << row << std::flush;
      std::cout << row << std::flush;
      deep_csv << scale << "," << exact(scene.time_step) << "," << r.tau_run << "," << r.deepest;
      for (const long n : r.deep_onsets)
        deep_csv << "," << (r.tau_run > 0 ? static_cast<double>(n) / r.tau_run : 0.0);
      deep_csv << "," << (r.unstable ? "unstable" : label) << "\n" << std::flush;
      if (r.unstable) {
        std::cerr << "dt " << scene.time_step << ": " << r.error << "\n";
        break;
      }
    }
  }

  draw_charts(out_dir);
  return 0;
}
