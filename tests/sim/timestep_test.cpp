// Time-step estimates and SJKR equilibrium overlaps against published and
// hand-derived numbers.
#include "sim/timestep.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "tests/sim/seed_scene.h"

namespace powderflow::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(Timestep, HertzValuesOfChungOoiTests1And2) {
  // dem-anchors 5.1: glass spheres R = 10 mm at +-10 m/s: F_max 10.7 kN,
  // delta_max 0.274 mm, t_c 40.3 us (three figures: 0.5 % tolerance).
  {
    const double y_eff = 1.0 / (2 * (1 - 0.2 * 0.2) / 48e9);
    const double m = 2800 * 4.0 / 3.0 * std::numbers::pi * 1e-6;
    const double r_eff = 0.005, m_eff = m / 2, v = 20;
    EXPECT_NEAR(hertz_max_force(r_eff, m_eff, y_eff, v) / 10.7e3, 1.0, 0.005);
    EXPECT_NEAR(hertz_max_overlap(r_eff, m_eff, y_eff, v) / 0.274e-3, 1.0, 0.005);
    EXPECT_NEAR(hertz_contact_time(r_eff, m_eff, y_eff, v) / 40.3e-6, 1.0, 0.005);
  }
  // Al alloy sphere R = 0.1 m at 0.2 m/s on a rigid plane (E* = E/(1-nu^2)):
  // 11.47 kN, 49.3 um, 0.726 ms.
  {
    const double y_eff = 70e9 / (1 - 0.33 * 0.33);
    const double m = 2699 * 4.0 / 3.0 * std::numbers::pi * 1e-3;
    EXPECT_NEAR(hertz_max_force(0.1, m, y_eff, 0.2) / 11.47e3, 1.0, 0.005);
    EXPECT_NEAR(hertz_max_overlap(0.1, m, y_eff, 0.2) / 49.3e-6, 1.0, 0.005);
    EXPECT_NEAR(hertz_contact_time(0.1, m, y_eff, 0.2) / 0.726e-3, 1.0, 0.005);
  }
}

TEST(Timestep, ContactTimeScalesAsSpeedToMinusOneFifth) {
  const double t1 = hertz_contact_time(0.25, 0.5, 5e6, 1.0);
  EXPECT_NEAR(hertz_contact_time(0.25, 0.5, 5e6, 0.01) / t1, std::pow(100.0, 0.2), 1e-12);
  // 2.9432 delta_max/v equals 2.9432 (15/16)^{2/5} (m*^2/(R* Y*^2 v))^{1/5}.
  EXPECT_NEAR(t1 / (2.9432 * std::pow(15.0 / 16.0, 0.4) * std::pow(0.25 / (0.25 * 25e12), 0.2)), 1.0, 1e-12);
}

TEST(Timestep, RayleighTimeByHand) {
  // r = 0.5, rho = 6/pi, Y = 9.25e6, nu = 0.3: G = 3.5577e6, sqrt(rho/G) = 7.3269e-4,
  // pi r sqrt(rho/G) = 1.15092e-3, / (0.1631*0.3 + 0.8766 = 0.92553) = 1.24352e-3.
  EXPECT_NEAR(rayleigh_time(0.5, 6 / std::numbers::pi, 9.25e6, 0.3), 1.24352e-3, 1e-7);
}

TEST(Timestep, SjkrEquilibriumBalancesTheForces) {
  const io::Scene s = test::seed_scene();
  const PairLaw law = make_pair_law(s, io::kLubricant, io::kBulk);
  const double r_l = 0.05, r_b = 0.5, r_eff = 1 / (1 / r_l + 1 / r_b);
  const double delta = sjkr_equilibrium_overlap(law, r_l, r_b);
  const double hertz = (4.0 / 3.0) * law.y_eff * std::sqrt(r_eff) * std::pow(delta, 1.5);
  EXPECT_NEAR(hertz, law.cohesion * contact::sjkr_area(delta, r_l, r_b), 1e-9 * hertz);
  // Small-overlap closed form (dem-anchors 1.5): within O(delta/r) of the exact root.
  const double closed = std::pow(3 * std::numbers::pi * law.cohesion * std::sqrt(r_eff) / (2 * law.y_eff), 2);
  EXPECT_NEAR(sjkr_equilibrium_overlap_small(law, r_l, r_b), closed, 1e-12 * closed);
  EXPECT_NEAR(delta / closed, 1.0, 0.01);
  // Y = 9.25e6 gives the paper's 0.5 % of the lubricant radius; Y = 5e6 gives the
  // 1.7 % measured with LIGGGHTS (PHYSICS.md).
  EXPECT_NEAR(delta / r_l, 0.005, 1e-4);
  io::Scene soft = s;
  soft.youngs_modulus = 5e6;
  EXPECT_NEAR(sjkr_equilibrium_overlap(make_pair_law(soft, io::kLubricant, io::kBulk), r_l, r_b) / r_l, 0.017,
              0.0005);
  // Plane: A = pi delta (2R - delta), R* = R.
  const double wall = sjkr_equilibrium_overlap(law, r_l, kInf);
  EXPECT_NEAR((4.0 / 3.0) * law.y_eff * std::sqrt(r_l) * std::pow(wall, 1.5),
              law.cohesion * std::numbers::pi * wall * (2 * r_l - wall), 1e-9 * law.cohesion * wall);
  EXPECT_EQ(sjkr_equilibrium_overlap(make_pair_law(s, io::kBulk, io::kBulk), 0.5, 0.5), 0.0);
}

TEST(Timestep, SjkrWithoutEquilibriumIsInfinite) {
  io::Scene s = test::seed_scene();
  s.pair[io::kBulk][io::kLubricant].cohesion = s.pair[io::kLubricant][io::kBulk].cohesion = 1e9;
  EXPECT_TRUE(std::isinf(sjkr_equilibrium_overlap(make_pair_law(s, io::kLubricant, io::kBulk), 0.05, 0.5)));
}

TEST(Timestep, ReportCoversEveryPairIncludingCrossPairs) {
  const io::Scene s = test::seed_scene();
  const TimestepReport rep = estimate_timestep(s, 1.0);
  ASSERT_EQ(rep.species.size(), 2u);
  std::vector<std::string> names;
  for (const auto& p : rep.pairs) names.push_back(p.pair);
  for (const char* want : {"bulk-bulk", "bulk-lubricant", "bulk-bed", "bulk-wall", "lubricant-lubricant",
                           "lubricant-bed", "lubricant-wall"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), want), names.end()) << want;
  }
  // Lubricant-lubricant is the fastest contact: R* = 0.025, m* = 1/4800.
  const double y_eff = effective_youngs_modulus(9.25e6, 0.3);
  const double t_ll = hertz_contact_time(0.025, 1.0 / 4800, y_eff, 1.0);
  EXPECT_NEAR(rep.min_contact_time, t_ll, 1e-12 * t_ll);
  EXPECT_NEAR(rep.stable_dt, t_ll / kStepsPerContact, 1e-15);
  EXPECT_NEAR(rep.restitution_dt, t_ll / steps_per_contact(0.051), 1e-15);
  EXPECT_EQ(steps_per_contact(0.051), 150.0);
  // Smallest bulk particle (uniform, 15 %): d = 0.85, m = 0.85^3.
  const auto bb =
      std::find_if(rep.pairs.begin(), rep.pairs.end(), [](auto& p) { return p.pair == "bulk-bulk"; });
  EXPECT_NEAR(bb->m_eff, 0.5 * std::pow(0.85, 3), 1e-12);
  const auto lw =
      std::find_if(rep.pairs.begin(), rep.pairs.end(), [](auto& p) { return p.pair == "lubricant-wall"; });
  EXPECT_NEAR(lw->r_eff, 0.05, 1e-15);
  EXPECT_NEAR(lw->overlap_eq_fraction, sjkr_equilibrium_overlap(make_pair_law(s, 1, 2), 0.05, kInf) / 0.05,
              1e-12);
  EXPECT_NE(format_timestep_report(rep).find("lubricant-lubricant"), std::string::npos);

  io::Scene no_lub = s;
  no_lub.lubricant.count = 0;
  EXPECT_EQ(estimate_timestep(no_lub, 1.0).pairs.size(), 3u);  // bulk-bulk, bulk-bed, bulk-wall
}

TEST(Timestep, GaussianSizesAreBoundedAtTheirCut) {
  // sim::build_chute cuts a gaussian at io::kGaussianCutSigmas = 3: at p = 0.1 the smallest bulk
  // particle is d = 0.7, the contact time's bound, not the 2-sigma 0.8.
  io::Scene s = test::seed_scene();
  s.bulk.distribution = io::SizeDistribution::kGaussian;
  s.bulk.polydispersity = 0.1;
  const TimestepReport rep = estimate_timestep(s, 1.0);
  const auto bb =
      std::find_if(rep.pairs.begin(), rep.pairs.end(), [](auto& p) { return p.pair == "bulk-bulk"; });
  ASSERT_NE(bb, rep.pairs.end());
  EXPECT_NEAR(bb->m_eff, 0.5 * std::pow(0.7, 3), 1e-12);
  EXPECT_NEAR(rep.species[0].radius, 0.35, 1e-15);
}

}  // namespace
}  // namespace powderflow::sim
