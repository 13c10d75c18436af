// Critical time-step estimates over every pair type of a scene (cross pairs
// included), and the SJKR equilibrium overlaps, printed by the engine at
// start-up. Formulas: dem-anchors 1.5, 1.8 and 5.4; numbers in docs/physics.md.
#pragma once

#include <string>
#include <vector>

#include "io/scene.h"
#include "sim/contact_law.h"

namespace powderflow::sim {

// Steps per elastic Hertz contact (t_c / dt at the fastest impact), measured
// with sim/collision (docs/physics.md, "Time step"): velocity Verlet breaks
// down at ~2 steps (omega_max dt = 2) and keeps e = 1 within 1 % from ~7.
// kStepsPerContact is the stability estimate; steps_per_contact(e) is what
// keeps the calibrated restitution within 1 % over impact speeds 0.01-1
// (0.7: 20, 0.3: 30, 0.051: 150; the half-step velocity in the damping and the
// delta^{1/4} damping at the end of the contact cost O(1/N)).
inline constexpr double kStepsPerContact = 20.0;
double steps_per_contact(double restitution);

// Hertz elastic impact at relative speed v (dem-anchors 5.1, 5.4):
// delta_max = (15 m* v^2 / (16 Y* sqrt(R*)))^{2/5}, F_max = (4/3) Y* sqrt(R*) delta_max^{3/2},
// t_c = 2.9432 delta_max / v = 2.868 (m*^2 / (R* Y*^2 v))^{1/5}
// (the constant of the second form is 2.9432 (15/16)^{2/5}; LIGGGHTS rounds it to
// 2.87, dem-anchors 5.4 writes 2.9432 there, which overstates t_c by 2.6 %).
double hertz_max_overlap(double r_eff, double m_eff, double y_eff, double speed);
double hertz_max_force(double r_eff, double m_eff, double y_eff, double speed);
double hertz_contact_time(double r_eff, double m_eff, double y_eff, double speed);

// Rayleigh time of one sphere (LG fix_check_timestep_gran; dem-anchors 1.8):
// dt_R = pi r sqrt(rho/G) / (0.1631 nu + 0.8766), G = Y / (2 (1 + nu)).
double rayleigh_time(double radius, double density, double youngs, double poisson);

// Overlap where Hertz repulsion (4/3) Y* sqrt(R*) delta^{3/2} balances the SJKR
// pull C A(delta) with no load. r_j = +inf: a plane. Returns 0 without cohesion
// and +inf when cohesion wins at every overlap below the smaller radius.
// sjkr_equilibrium_overlap solves with the law's exact area (bisection);
// the small-overlap form, A = 2 pi R* delta, is delta_eq = (3 pi C sqrt(R*) / (2 Y*))^2.
double sjkr_equilibrium_overlap(const PairLaw& law, double r_i, double r_j);
double sjkr_equilibrium_overlap_small(const PairLaw& law, double r_i, double r_j);

struct SpeciesTimestep {
  std::string species;
  double radius = 0.0;    // smallest radius of the species, d_p
  double density = 0.0;   // m_p / d_p^3
  double rayleigh = 0.0;  // tau
};

struct PairTimestep {
  std::string pair;                 // "bulk-lubricant", ..., "lubricant-wall"
  double r_eff = 0.0, m_eff = 0.0;  // of the smallest particles of the two species
  double contact_time = 0.0;        // Hertz t_c at the report's speed, tau
  double restitution = 1.0;
  double steps_needed = 0.0;         // steps_per_contact(restitution)
  double overlap_eq = 0.0;           // SJKR equilibrium overlap (mean particles; 0 = no cohesion)
  double overlap_eq_fraction = 0.0;  // overlap_eq / smaller mean radius
};

struct TimestepReport {
  double speed = 0.0;                    // relative impact speed the contact times assume, sqrt(g d_p)
  std::vector<SpeciesTimestep> species;  // bulk, lubricant (the bed is frozen)
  std::vector<PairTimestep> pairs;       // every mobile pair, bed and wall pairs included
  double min_contact_time = 0.0;
  double stable_dt = 0.0;       // min t_c / kStepsPerContact: stable, e >= 0.5 within 1 %
  double restitution_dt = 0.0;  // min over pairs of t_c / steps_per_contact(e): every e within 1 %
};

// Mobile species with count 0 are left out. The bed is frozen (m = +inf);
// the wall pairs appear when scene.bed_backing_wall is set.
TimestepReport estimate_timestep(const io::Scene& scene, double speed);

// A print-ready table of the report, one line per species and per pair.
std::string format_timestep_report(const TimestepReport& report);

}  // namespace powderflow::sim
