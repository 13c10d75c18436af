#include "sim/timestep.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

namespace powderflow::sim {

double hertz_max_overlap(double r_eff, double m_eff, double y_eff, double speed) {
  return std::pow(15.0 * m_eff * speed * speed / (16.0 * y_eff * std::sqrt(r_eff)), 0.4);
}

double hertz_max_force(double r_eff, double m_eff, double y_eff, double speed) {
  return (4.0 / 3.0) * y_eff * std::sqrt(r_eff) *
         std::pow(hertz_max_overlap(r_eff, m_eff, y_eff, speed), 1.5);
}

double hertz_contact_time(double r_eff, double m_eff, double y_eff, double speed) {
  return 2.9432 * hertz_max_overlap(r_eff, m_eff, y_eff, speed) / speed;
}

double steps_per_contact(double restitution) {
  if (restitution >= 0.5) return kStepsPerContact;
  return restitution >= 0.25 ? 30.0 : 150.0;
}

double rayleigh_time(double radius, double density, double youngs, double poisson) {
  const double shear = youngs / (2.0 * (1.0 + poisson));
  return std::numbers::pi * radius * std::sqrt(density / shear) / (0.1631 * poisson + 0.8766);
}

double sjkr_equilibrium_overlap_small(const PairLaw& law, double r_i, double r_j) {
  const double r_eff = 1.0 / (1.0 / r_i + 1.0 / r_j);
  const double root = 3.0 * std::numbers::pi * law.cohesion * std::sqrt(r_eff) / (2.0 * law.y_eff);
  return root * root;
}

double sjkr_equilibrium_overlap(const PairLaw& law, double r_i, double r_j) {
  if (law.cohesion <= 0.0) return 0.0;
  const double r_eff = 1.0 / (1.0 / r_i + 1.0 / r_j);
  const auto area = [&](double overlap) {
    return law.cohesion_model == io::CohesionModel::kSjkr ? contact::sjkr_area(overlap, r_i, r_j)
                                                          : contact::sjkr2_area(overlap, r_i, r_j);
  };
  // Net repulsion divided by delta: -C A/delta < 0 at delta -> 0, rising with delta.
  const auto net = [&](double overlap) {
    return (4.0 / 3.0) * law.y_eff * std::sqrt(r_eff * overlap) - law.cohesion * area(overlap) / overlap;
  };
  double lo = 0.0, hi = std::min(r_i, r_j);
  if (net(hi) <= 0.0) return std::numeric_limits<double>::infinity();
  for (int iter = 0; iter < 200 && hi - lo > 1e-15 * hi; ++iter) {
    const double mid = 0.5 * (lo + hi);
    (net(mid) < 0.0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

namespace {

struct Partner {
  std::string name;
  int species;          // law species code
  double r_min, m_min;  // smallest particle (contact time)
  double r_mean;        // mean particle (equilibrium overlap)
};

}  // namespace

TimestepReport estimate_timestep(const io::Scene& scene, double speed) {
  const double inf = std::numeric_limits<double>::infinity();
  TimestepReport report;
  report.speed = speed;

  std::vector<Partner> mobile;
  for (int s : {io::kBulk, io::kLubricant}) {
    const io::SpeciesSpec& spec = s == io::kBulk ? scene.bulk : scene.lubricant;
    if (spec.count == 0) continue;
    const double d_min = spec.smallest_diameter();
    const double m_min = spec.density * std::numbers::pi / 6.0 * d_min * d_min * d_min;
    mobile.push_back({io::kSpeciesNames[s], s, 0.5 * d_min, m_min, 0.5 * spec.diameter});
    report.species.push_back(
        {io::kSpeciesNames[s], 0.5 * d_min, spec.density,
         rayleigh_time(0.5 * d_min, spec.density, scene.youngs_modulus, scene.poisson_ratio)});
  }
  std::vector<Partner> partners = mobile;
  partners.push_back({"bed", io::kBed, 0.5 * scene.bed_diameter, inf, 0.5 * scene.bed_diameter});
  if (scene.bed_backing_wall) partners.push_back({"wall", io::kBed, inf, inf, inf});

  report.min_contact_time = inf;
  report.restitution_dt = inf;
  for (std::size_t i = 0; i < mobile.size(); ++i) {
    for (std::size_t j = i; j < partners.size(); ++j) {
      const Partner& p = mobile[i];
      const Partner& q = partners[j];
      const PairLaw law = make_pair_law(scene, p.species, q.species);
      PairTimestep row;
      row.pair = p.name + "-" + q.name;
      row.r_eff = 1.0 / (1.0 / p.r_min + 1.0 / q.r_min);
      row.m_eff = 1.0 / (1.0 / p.m_min + 1.0 / q.m_min);
      row.contact_time = hertz_contact_time(row.r_eff, row.m_eff, law.y_eff, speed);
      row.restitution = law.restitution;
      row.steps_needed = steps_per_contact(law.restitution);
      report.restitution_dt = std::min(report.restitution_dt, row.contact_time / row.steps_needed);
      row.overlap_eq = sjkr_equilibrium_overlap(law, p.r_mean, q.r_mean);
      row.overlap_eq_fraction = row.overlap_eq / std::min(p.r_mean, q.r_mean);
      report.min_contact_time = std::min(report.min_contact_time, row.contact_time);
      report.pairs.push_back(row);
    }
  }
  report.stable_dt = report.min_contact_time / kStepsPerContact;
  return report;
}

std::string format_timestep_report(const TimestepReport& report) {
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line, "Rayleigh time per species (smallest particle):\n");
  out += line;
  for (const auto& s : report.species) {
    std::snprintf(line, sizeof line, "  %-10s r = %-8.4g rho = %-10.4g dt_R = %.4g tau\n", s.species.c_str(),
                  s.radius, s.density, s.rayleigh);
    out += line;
  }
  std::snprintf(line, sizeof line,
                "Hertz contact time at relative speed %.3g sqrt(g d_p) (smallest particles):\n",
                report.speed);
  out += line;
  std::snprintf(line, sizeof line, "  %-20s %-10s %-10s %-10s %-6s %-6s %-14s %s\n", "pair", "R*", "m*",
                "t_c", "e", "steps", "SJKR delta_eq", "delta_eq/r");
  out += line;
  for (const auto& p : report.pairs) {
    std::snprintf(line, sizeof line, "  %-20s %-10.4g %-10.4g %-10.4g %-6.3g %-6.0f %-14.4g %.4g\n",
                  p.pair.c_str(), p.r_eff, p.m_eff, p.contact_time, p.restitution, p.steps_needed,
                  p.overlap_eq, p.overlap_eq_fraction);
    out += line;
  }
  std::snprintf(line, sizeof line,
                "stable dt = min t_c / %.0f = %.4g tau; restitution within 1 %%: dt <= %.4g tau\n",
                kStepsPerContact, report.stable_dt, report.restitution_dt);
  out += line;
  return out;
}

}  // namespace powderflow::sim
