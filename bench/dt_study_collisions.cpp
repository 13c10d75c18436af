// Speed against accuracy, binary-collision part: for every pair type of a scene,
// the time step (from the paper's 1e-5 up to where the scheme fails) against the
// error in restitution and contact time, for three schemes: the closed-form
// LIGGGHTS hertz damping, the same with powderflow's start-up calibration, and
// the paper's hertz-stiffness form. Repeated for softer particles (Young's
// modulus and cohesion scaled together, so the cohesive overlap stays the same).
//   bench_dt_study_collisions SCENE.ini OUT_DIR [key=value ...]
// writes OUT_DIR/dt_collisions.csv and charts OUT_DIR/dt_restitution_<scheme>.png,
// OUT_DIR/dt_stiffness.png (log10 axes; unstable steps drawn on the top edge).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include "io/scene.h"
#include "sim/collision.h"
#include "sim/contact_law.h"
#include "viz/chart.h"

#include <filesystem>
#include <fstream>
#include <map>

namespace pf = powderflow;
using pf::sim::PairLaw;

namespace {

struct Pair {
  int a, b;
  const char* name;
};

struct Errors {
  double e_error = 0;   // max |e - target| / target over the speeds
  double tc_error = 0;  // max |t_c - t_c(reference dt)| / t_c(reference)
  bool failed = false;
};

constexpr double kSpeeds[] = {0.01, 0.1, 1.0};  // two decades of impact speed, sqrt(g d_p)

Errors measure(PairLaw law, const pf::sim::SpeciesParticle& pi, const pf::sim::SpeciesParticle& pj, double dt,
               const char* scheme, const std::vector<double>& tc_reference) {
  Errors out;
  try {
    if (std::string(scheme) == "calibrated") {
      pf::sim::calibrate_damping(law, pi.radius, pj.radius, pi.mass, pj.mass, dt);
    }
    law.cohesion = 0;  // e is the dashpot's (cohesive pairs would stick at low speed)
    for (std::size_t k = 0; k < std::size(kSpeeds); ++k) {
      const auto r = pf::sim::normal_impact(law, pi.radius, pj.radius, pi.mass, pj.mass, kSpeeds[k], dt);
      if (!std::isfinite(r.restitution) || r.restitution > 1.0 + 1e-9 || r.steps_in_contact < 2) {
        out.failed = true;
        return out;
      }
      out.e_error = std::max(out.e_error, std::abs(r.restitution - law.restitution) / law.restitution);
      if (!tc_reference.empty()) {
        out.tc_error = std::max(out.tc_error, std::abs(r.contact_time - tc_reference[k]) / tc_reference[k]);
      }
    }
  } catch (const std::exception&) {
    out.failed = true;
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: bench_dt_study_collisions SCENE.ini OUT_DIR [key=value ...]\n";
    return 2;
  }
  const std::filesystem::path out_dir = argv[2];
  std::filesystem::create_directories(out_dir);
  std::ofstream csv(out_dir / "dt_collisions.csv");
  const std::vector<std::string> base_overrides(argv + 3, argv + argc);
  // (scale, scheme, pair) -> series of (log10 dt, log10 error); unstable dt per key.
  std::map<std::string, pf::viz::Series> e_series, unstable_series;
  const Pair pairs[] = {{pf::io::kBulk, pf::io::kBulk, "bulk-bulk"},
                        {pf::io::kBulk, pf::io::kLubricant, "bulk-lubricant"},
                        {pf::io::kLubricant, pf::io::kLubricant, "lubricant-lubricant"},
                        {pf::io::kBulk, pf::io::kBed, "bulk-bed"},
                        {pf::io::kLubricant, pf::io::kBed, "lubricant-bed"}};
  const double dts[] = {1e-6, 2e-6, 5e-6, 1e-5, 2e-5, 5e-5, 1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3};
  const char* schemes[] = {"closed-form", "calibrated", "hertz-stiffness"};
  csv << "stiffness_scale,youngs_modulus,pair,scheme,dt,steps_per_contact,e_target,e_rel_error,tc_rel_error,status\n";
  for (double scale : {1.0, 0.1, 0.01, 0.001}) {
    for (const char* scheme : schemes) {
      std::vector<std::string> overrides = base_overrides;
      const pf::io::Scene base = pf::io::read_scene(argv[1], base_overrides);
      overrides.push_back("contact.youngs_modulus=" + std::to_string(base.youngs_modulus * scale));
      for (auto [a, b, name] : pairs) {
        overrides.push_back("cohesion." + pf::io::pair_name(a, b) + "=" +
                            std::to_string(base.pair[a][b].cohesion * scale));
      }
      if (std::string(scheme) == "hertz-stiffness") overrides.push_back("contact.normal_model=hertz-stiffness");
      const pf::io::Scene scene = pf::io::read_scene(argv[1], overrides);
      for (auto [a, b, name] : pairs) {
        const PairLaw law = pf::sim::make_pair_law(scene, a, b);
        const auto pi = pf::sim::mean_particle(scene, a), pj = pf::sim::mean_particle(scene, b);
        // Reference contact times: the smallest dt, same scheme.
        std::vector<double> tc_ref;
        {
          PairLaw l = law;
          l.cohesion = 0;
          for (double v : kSpeeds) tc_ref.push_back(pf::sim::normal_impact(l, pi.radius, pj.radius, pi.mass, pj.mass, v, dts[0]).contact_time);
        }
        for (double dt : dts) {
          const Errors err = measure(law, pi, pj, dt, scheme, tc_ref);
          char row[256];
          std::snprintf(row, sizeof row, "%g,%g,%s,%s,%g,%.4g,%g,%.4g,%.4g,%s\n", scale, scene.youngs_modulus, name,
                        scheme, dt, tc_ref[1] / dt, law.restitution, err.failed ? NAN : err.e_error,
                        err.failed ? NAN : err.tc_error, err.failed ? "unstable" : "ok");
          csv << row;
          std::cout << row;
          const std::string key = std::to_string(scale) + "|" + scheme + "|" + name;
          auto& series = err.failed ? unstable_series[key] : e_series[key];
          series.x.push_back(std::log10(dt));
          series.y.push_back(err.failed ? 0.0 : std::log10(std::max(err.e_error, 1e-7)));
          if (err.failed) break;  // larger steps fail too
        }
      }
    }
  }
  // Restitution error against dt per scheme at the scene's stiffness.
  for (const char* scheme : schemes) {
    pf::viz::Chart chart;
    chart.title = std::string("Binary restitution error, ") + scheme + " damping (max over v = 0.01, 0.1, 1)";
    chart.x_label = "log10 time step (tau)";
    chart.y_label = "log10 relative error in e (top edge: unstable)";
    chart.y_range = std::array<double, 2>{-6, 0.3};
    for (auto [a, b, name] : pairs) {
      const std::string key = std::to_string(1.0) + "|" + scheme + "|" + name;
      auto s = e_series[key];
      s.label = name;
      chart.series.push_back(s);
      if (unstable_series.count(key)) {
        auto u = unstable_series[key];
        u.label = "";
        u.style = pf::viz::SeriesStyle::kPoints;
        chart.series.push_back(u);
      }
    }
    chart.series.push_back({.label = "1 % target", .x = {-6, -2}, .y = {-2, -2}, .style = pf::viz::SeriesStyle::kLine,
                            .color = std::array<double, 3>{0.5, 0.5, 0.5}});
    pf::viz::write_chart_png(chart, out_dir / (std::string("dt_restitution_") + scheme + ".png"));
  }
  // Softer particles: the lubricant-lubricant pair (the stiffest constraint), calibrated.
  pf::viz::Chart chart;
  chart.title = "lubricant-lubricant e error vs dt for softer particles (Y and C scaled together), calibrated";
  chart.x_label = "log10 time step (tau)";
  chart.y_label = "log10 relative error in e (top edge: unstable)";
  chart.y_range = std::array<double, 2>{-6, 0.3};
  for (double scale : {1.0, 0.1, 0.01, 0.001}) {
    const std::string key = std::to_string(scale) + "|calibrated|lubricant-lubricant";
    auto s = e_series[key];
    char label[64];
    std::snprintf(label, sizeof label, "Y x %g", scale);
    s.label = label;
    chart.series.push_back(s);
    if (unstable_series.count(key)) {
      auto u = unstable_series[key];
      u.style = pf::viz::SeriesStyle::kPoints;
      chart.series.push_back(u);
    }
  }
  chart.series.push_back({.label = "1 % target", .x = {-6, -2}, .y = {-2, -2}, .style = pf::viz::SeriesStyle::kLine,
                          .color = std::array<double, 3>{0.5, 0.5, 0.5}});
  pf::viz::write_chart_png(chart, out_dir / "dt_stiffness.png");
  return 0;
}
