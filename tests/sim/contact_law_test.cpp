// Unit tests of the contact law: pair construction, the sub-model formulas,
// the Coulomb cap and the history projection. Each value is derived here from
// the formula's source (dem-anchors 1.1-1.5), not from the code's output.
#include "sim/contact_law.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "tests/sim/seed_scene.h"

namespace powderflow::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

ContactInput touching(double overlap, double r_i, double r_j, double m_i, double m_j) {
  ContactInput in;
  in.overlap = overlap;
  in.r_i = r_i;
  in.r_j = r_j;
  in.m_i = m_i;
  in.m_j = m_j;
  in.distance = r_i + r_j - overlap;
  in.n = Vec3::UnitZ();
  return in;
}

TEST(ContactLaw, EffectiveModuliOfOneMaterial) {
  const double y = 9.25e6, nu = 0.3;
  EXPECT_NEAR(effective_youngs_modulus(y, nu), y / (2 * (1 - nu * nu)), 1e-9 * y);
  // G* = 1/[(2-nu)/G + (2-nu)/G] with G = Y/(2(1+nu)) (dem-anchors 1.1).
  const double g = y / (2 * (1 + nu));
  EXPECT_NEAR(effective_shear_modulus(y, nu), 1.0 / (2 * (2 - nu) / g), 1e-9 * y);
}

TEST(ContactLaw, BetaInvertsTheDampedOscillatorRestitution) {
  // Hand value: ln 0.7 = -0.3566749, sqrt(ln^2 + pi^2) = 3.1617745.
  EXPECT_NEAR(restitution_beta(0.7), -0.3566749 / 3.1617745, 1e-7);
  EXPECT_EQ(restitution_beta(1.0), 0.0);
  // e = exp(pi beta / sqrt(1 - beta^2)) is the linear spring-dashpot relation (dem-anchors 5.4).
  for (double e : {0.9, 0.7, 0.3, 0.051, 0.01}) {
    const double b = restitution_beta(e);
    EXPECT_NEAR(std::exp(std::numbers::pi * b / std::sqrt(1 - b * b)), e, 1e-12) << e;
  }
}

TEST(ContactLaw, RejectsRestitutionOutsideZeroOne) {
  for (double e : {0.0, -0.2, 1.5}) {
    io::Scene s = test::seed_scene();
    s.pair[io::kBulk][io::kLubricant].restitution = e;
    s.pair[io::kLubricant][io::kBulk].restitution = e;
    try {
      make_pair_law(s, io::kLubricant, io::kBulk);
      FAIL() << "accepted e = " << e;
    } catch (const std::invalid_argument& err) {
      EXPECT_NE(std::string(err.what()).find("bulk-lubricant"), std::string::npos) << err.what();
    }
  }
  EXPECT_THROW(restitution_beta(std::nan("")), std::invalid_argument);
}

TEST(ContactLaw, PairLawIsSymmetricAndTakesTheTable) {
  const io::Scene s = test::seed_scene();
  for (int a = 0; a < io::kNumSpecies; ++a) {
    for (int b = 0; b < io::kNumSpecies; ++b) {
      const PairLaw ab = make_pair_law(s, a, b), ba = make_pair_law(s, b, a);
      EXPECT_EQ(ab.y_eff, ba.y_eff);
      EXPECT_EQ(ab.beta, ba.beta);
      EXPECT_EQ(ab.friction, ba.friction);
      EXPECT_EQ(ab.cohesion, ba.cohesion);
      EXPECT_EQ(ab.restitution, s.pair[a][b].restitution);
    }
  }
  const PairLaw lb = make_pair_law(s, io::kLubricant, io::kBulk);
  EXPECT_EQ(lb.friction, 0.1);
  EXPECT_EQ(lb.cohesion, 8e4);
  EXPECT_EQ(lb.damping_scale, 1.0);
  EXPECT_EQ(make_pair_law(s, io::kLubricant, io::kLubricant).cohesion, 0.0);
}

TEST(ContactLaw, SpeciesMassesInBothHeavinessReadings) {
  const io::Scene density = test::seed_scene(io::HeavinessReading::kDensity);
  EXPECT_NEAR(mean_particle(density, io::kBulk).mass, 1.0, 1e-12);
  EXPECT_NEAR(mean_particle(density, io::kLubricant).mass, 1.0 / 2400.0, 1e-15);
  const io::Scene mass = test::seed_scene(io::HeavinessReading::kMass);
  EXPECT_NEAR(mean_particle(mass, io::kLubricant).mass, 1.0 / 2.4, 1e-12);
  EXPECT_TRUE(std::isinf(mean_particle(mass, io::kBed).mass));
}

TEST(ContactLaw, HertzElasticAndDampingTerms) {
  const io::Scene s = test::seed_scene();
  const PairLaw law = make_pair_law(s, io::kBulk, io::kBulk);
  const double r_eff = 0.25, m_eff = 0.5, delta = 1e-3;
  ContactInput in = touching(delta, 0.5, 0.5, 1.0, 1.0);
  Vec3 shear = Vec3::Zero();
  const double elastic = (4.0 / 3.0) * law.y_eff * std::sqrt(r_eff) * std::pow(delta, 1.5);
  EXPECT_NEAR(evaluate_contact(law, in, shear, 1e-5).f_normal, elastic, 1e-9 * elastic);

  in.v_rel = Vec3(0, 0, -0.5);  // approaching: damping adds repulsion
  const double s_n = 2 * law.y_eff * std::sqrt(r_eff * delta);
  const double gamma_n = -2 * std::sqrt(5.0 / 6.0) * law.beta * std::sqrt(s_n * m_eff);
  const ContactOutput out = evaluate_contact(law, in, shear, 1e-5);
  EXPECT_NEAR(out.f_normal, elastic + 0.5 * gamma_n, 1e-9 * elastic);
  EXPECT_TRUE(out.f_tangential.isZero());
  EXPECT_NEAR(out.force.z(), out.f_normal, 1e-12 * elastic);
}

// CDT (dem-anchors 1.6): |torque| = mu_r k_n delta R* against w_i - w_j, its
// part along the normal removed; none without relative spin or without mu_r.
TEST(ContactLaw, RollingFrictionOpposesTheRelativeSpinWithoutTwisting) {
  io::Scene s = test::seed_scene();
  s.pair[io::kBulk][io::kLubricant].rolling_friction = 0.2;
  const PairLaw law = make_pair_law(s, io::kLubricant, io::kBulk);
  EXPECT_EQ(law.rolling_friction, 0.2);
  const double r_i = 0.05, r_j = 0.5, delta = 1e-4, r_eff = 1.0 / (1.0 / r_i + 1.0 / r_j);
  ContactInput in = touching(delta, r_i, r_j, 1e-3, 1.0);  // n = z
  in.w_rel = Vec3(3.0, 0.0, 4.0);                          // |w| = 5, twist part 4
  Vec3 shear = Vec3::Zero();
  const ContactOutput out = evaluate_contact(law, in, shear, 1e-6);
  const double f_elastic = (4.0 / 3.0) * law.y_eff * std::sqrt(r_eff) * std::pow(delta, 1.5);
  const double full = 0.2 * f_elastic * r_eff;
  EXPECT_NEAR(out.torque_rolling.x(), -full * 3.0 / 5.0, 1e-12 * full);
  EXPECT_EQ(out.torque_rolling.y(), 0.0);
  EXPECT_NEAR(out.torque_rolling.z(), 0.0, 1e-15 * full);
  // Cohesion and damping load the contact but not the lever: F_el only.
  EXPECT_GT(std::abs(out.f_normal - f_elastic), 0.1 * f_elastic);

  in.w_rel = Vec3(0.0, 0.0, 7.0);  // pure twist
  EXPECT_NEAR(evaluate_contact(law, in, shear, 1e-6).torque_rolling.norm(), 0.0, 1e-15 * full);
  in.w_rel = Vec3::Zero();
  EXPECT_TRUE(evaluate_contact(law, in, shear, 1e-6).torque_rolling.isZero());
  in.w_rel = Vec3(3.0, 0.0, 4.0);
  const PairLaw none = make_pair_law(test::seed_scene(), io::kLubricant, io::kBulk);
  EXPECT_TRUE(evaluate_contact(none, in, shear, 1e-6).torque_rolling.isZero());

  s.pair[io::kBulk][io::kLubricant].rolling_friction = -0.1;
  EXPECT_THROW(make_pair_law(s, io::kBulk, io::kLubricant), std::invalid_argument);
}

TEST(ContactLaw, PlaneIsASphereOfInfiniteRadiusAndMass) {
  const io::Scene s = test::seed_scene();
  const PairLaw law = make_pair_law(s, io::kLubricant, io::kBed);
  const double r = 0.05, m = 1.0 / 2400.0, delta = 2e-4;
  ContactInput in = touching(delta, r, kInf, m, kInf);
  in.v_rel = Vec3(0, 0, -0.1);
  Vec3 shear = Vec3::Zero();
  const ContactOutput out = evaluate_contact(law, in, shear, 1e-6);
  const double sqrt_rd = std::sqrt(r * delta);
  const double gamma_n = -2 * std::sqrt(5.0 / 6.0) * law.beta * std::sqrt(2 * law.y_eff * sqrt_rd * m);
  const double area = std::numbers::pi * (r * r - (r - delta) * (r - delta));  // LIGGGHTS wall form
  const double expected = (4.0 / 3.0) * law.y_eff * sqrt_rd * delta + 0.1 * gamma_n - law.cohesion * area;
  EXPECT_NEAR(out.f_normal, expected, 1e-9 * std::abs(expected));
}

TEST(ContactLaw, SjkrAreaIsTheIntersectionCircle) {
  for (double delta : {1e-7, 1e-4, 1e-2}) {
    const double r_i = 0.05, r_j = 0.5, d = r_i + r_j - delta;
    // Circle of the two-sphere intersection: x = (d^2 - r_j^2 + r_i^2)/(2d), a^2 = r_i^2 - x^2,
    // evaluated in long double to survive the cancellation.
    const long double x = (static_cast<long double>(d) * d - static_cast<long double>(r_j) * r_j +
                           static_cast<long double>(r_i) * r_i) /
                          (2.0L * d);
    const double a2 = static_cast<double>(static_cast<long double>(r_i) * r_i - x * x);
    EXPECT_NEAR(contact::sjkr_area(delta, r_i, r_j), std::numbers::pi * a2, 1e-9 * std::numbers::pi * a2)
        << delta;
  }
  const double r_eff = 0.05 * 0.5 / 0.55;
  EXPECT_NEAR(contact::sjkr_area(1e-8, 0.05, 0.5), 2 * std::numbers::pi * r_eff * 1e-8,
              1e-6 * 2 * std::numbers::pi * r_eff * 1e-8);
  EXPECT_NEAR(contact::sjkr2_area(1e-4, 0.05, 0.5), 4 * std::numbers::pi * r_eff * 1e-4, 1e-15);
  EXPECT_NEAR(contact::sjkr2_area(1e-4, 0.05, kInf), 2 * std::numbers::pi * 0.05 * 1e-4, 1e-15);
}

TEST(ContactLaw, CoulombCapTruncatesHistoryAndDropsDamping) {
  const io::Scene s = test::seed_scene();
  const PairLaw law = make_pair_law(s, io::kBulk, io::kBulk);
  const double delta = 1e-3, dt = 1e-5;
  ContactInput in = touching(delta, 0.5, 0.5, 1.0, 1.0);
  in.v_rel = Vec3(0.3, 0, -0.2);  // sliding along x while approaching
  Vec3 shear(1e-2, 0, 0);         // far beyond the Coulomb limit
  const ContactOutput out = evaluate_contact(law, in, shear, dt);
  // The cap uses |F_n| with its damping term (LIGGGHTS Ft_friction = xmu*fabs(Fn)).
  EXPECT_NEAR(out.f_tangential.norm(), law.friction * std::abs(out.f_normal), 1e-12 * out.f_normal);
  EXPECT_LT(out.f_tangential.x(), 0.0);
  const double k_t = 8 * law.g_eff * std::sqrt(0.25 * delta);
  EXPECT_NEAR(k_t * shear.norm(), out.f_tangential.norm(), 1e-9 * out.f_tangential.norm());
  EXPECT_NEAR(shear.x(), -out.f_tangential.x() / k_t, 1e-15);
}

TEST(ContactLaw, StickingAddsTangentialDamping) {
  const io::Scene s = test::seed_scene();
  const PairLaw law = make_pair_law(s, io::kBulk, io::kBulk);
  const double delta = 1e-3, dt = 1e-5, r_eff = 0.25, m_eff = 0.5;
  ContactInput in = touching(delta, 0.5, 0.5, 1.0, 1.0);
  in.v_rel = Vec3(0, 0.01, 0);
  Vec3 shear(1e-7, 0, 0);
  const ContactOutput out = evaluate_contact(law, in, shear, dt);
  const double s_t = 8 * law.g_eff * std::sqrt(r_eff * delta);
  const double gamma_t = -2 * std::sqrt(5.0 / 6.0) * law.beta * std::sqrt(s_t * m_eff);
  EXPECT_NEAR(shear.y(), 0.01 * dt, 1e-18);
  EXPECT_NEAR(out.f_tangential.x(), -s_t * 1e-7, 1e-12);
  EXPECT_NEAR(out.f_tangential.y(), -s_t * 0.01 * dt - gamma_t * 0.01, 1e-9);
}

TEST(ContactLaw, TangentialReduceLowersTheCapByCohesion) {
  io::Scene s = test::seed_scene();
  s.tangential_reduce = true;
  const PairLaw law = make_pair_law(s, io::kBulk, io::kLubricant);
  const double delta = 2e-4;
  ContactInput in = touching(delta, 0.5, 0.05, 1.0, 1.0 / 2400);
  Vec3 shear(1.0, 0, 0);
  const ContactOutput out = evaluate_contact(law, in, shear, 1e-6);
  // out.f_normal = F_hertz - C A is what the cap sees here.
  EXPECT_NEAR(out.f_tangential.norm(), law.friction * std::abs(out.f_normal), 1e-12);
  s.tangential_reduce = false;
  const PairLaw plain = make_pair_law(s, io::kBulk, io::kLubricant);
  Vec3 shear2(1.0, 0, 0);
  const ContactOutput out2 = evaluate_contact(plain, in, shear2, 1e-6);
  const double hertz =
      (4.0 / 3.0) * plain.y_eff * std::sqrt(1.0 / (1 / 0.5 + 1 / 0.05)) * std::pow(delta, 1.5);
  EXPECT_NEAR(out2.f_tangential.norm(), plain.friction * hertz, 1e-9 * hertz);
}

TEST(ContactLaw, LiggghtsProjectsHistoryWithoutRescaling) {
  Vec3 xi(3e-6, 0, 4e-6);  // partly along the new normal z
  const Vec3 f = contact::tangential_liggghts(xi, Vec3::UnitZ(), Vec3::Zero(), 1.0, 0.0, 1.0, 1e-5);
  EXPECT_NEAR(xi.z(), 0.0, 1e-20);
  EXPECT_NEAR(xi.x(), 3e-6, 1e-20);  // magnitude shrinks from 5e-6 to 3e-6
  EXPECT_NEAR(f.x(), -3e-6, 1e-20);
}

TEST(ContactLaw, LammpsRescalesProjectedHistoryAndCapsSpringPlusDamping) {
  Vec3 xi(3e-6, 0, 4e-6);
  contact::tangential_lammps(xi, Vec3::UnitZ(), Vec3::Zero(), 1.0, 0.0, 1.0, 1e-5);
  EXPECT_NEAR(xi.z(), 0.0, 1e-20);
  EXPECT_NEAR(xi.x(), 5e-6, 1e-20);

  Vec3 big(1.0, 0, 0);
  const Vec3 v_t(0, 2.0, 0);
  const double k_t = 10.0, gamma_t = 3.0, cap = 0.5, dt = 1e-3;
  const Vec3 f = contact::tangential_lammps(big, Vec3::UnitZ(), v_t, k_t, gamma_t, cap, dt);
  EXPECT_NEAR(f.norm(), cap, 1e-12);
  // Luding eq. 20: k_t xi = -(F_t + gamma_t v_t).
  EXPECT_TRUE((k_t * big + f + gamma_t * v_t).isZero(1e-12));
}

TEST(ContactLaw, HertzStiffnessRestitutionOfTheDimensionlessImpact) {
  EXPECT_NEAR(hertz_stiffness_restitution(0.0), 1.0, 1e-5);
  double previous = 1.0;
  for (double eta : {0.1, 0.5, 1.0, 2.0}) {
    const double e = hertz_stiffness_restitution(eta);
    EXPECT_LT(e, previous);
    previous = e;
  }
  // Small eta: the energy lost is eta * integral of x^{1/2} x'^2 over the undamped
  // Hertz impact; with x'^2 = 1 - (4/5) x^{5/2} it is 2 eta * int_0^{x_m} x^{1/2}
  // (1 - (4/5) x^{5/2})^{1/2} dx, x_m = (5/4)^{2/5}. Quadrature below.
  const double x_m = std::pow(1.25, 0.4);
  double integral = 0.0;
  const int n = 200000;
  for (int k = 0; k < n; ++k) {
    const double x = (k + 0.5) * x_m / n;
    integral += std::sqrt(x) * std::sqrt(std::max(0.0, 1 - 0.8 * std::pow(x, 2.5))) * x_m / n;
  }
  const double eta = 1e-3;
  const double e_pred = std::sqrt(1.0 - 2.0 * 2.0 * eta * integral);  // 1/2 v^2 budget: dE = 2 eta I
  EXPECT_NEAR(hertz_stiffness_restitution(eta), e_pred, 1e-5);
}

}  // namespace
}  // namespace powderflow::sim
