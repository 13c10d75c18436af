// Verification of the contact law through two-body collisions integrated with
// the engine's velocity-Verlet scheme (sim/collision.h). Every expected value is
// a closed-form result or an independent integration; tolerances are stated.
#include "sim/collision.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "sim/timestep.h"
#include "tests/sim/seed_scene.h"

namespace powderflow::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::array<double, 5> kSpeeds = {0.01, 0.0316, 0.1, 0.316, 1.0};  // two decades

struct Partners {
  const char* name;
  int a, b;  // species for the law
  double r_i, r_j, m_i, m_j;
};

// The real pair types of the seed scene with its densities (density reading):
// free spheres, a sphere on a fixed bed sphere, and a sphere on the backing wall.
std::array<Partners, 6> seed_partners() {
  const io::Scene s = test::seed_scene();
  const double m_l = mean_particle(s, io::kLubricant).mass;
  return {{{"bulk-bulk", io::kBulk, io::kBulk, 0.5, 0.5, 1.0, 1.0},
           {"bulk-lubricant", io::kBulk, io::kLubricant, 0.5, 0.05, 1.0, m_l},
           {"lubricant-lubricant", io::kLubricant, io::kLubricant, 0.05, 0.05, m_l, m_l},
           {"bulk-bed (fixed sphere)", io::kBulk, io::kBed, 0.5, 0.5, 1.0, kInf},
           {"lubricant-bed (fixed sphere)", io::kLubricant, io::kBed, 0.05, 0.5, m_l, kInf},
           {"lubricant-wall (plane)", io::kLubricant, io::kBed, 0.05, kInf, m_l, kInf}}};
}

// The dt the engine is told to use for the seed scene at relative speeds up to 1.
double seed_run_dt() { return estimate_timestep(test::seed_scene(), 1.0).restitution_dt; }

TEST(Collision, ElasticHertzImpactMatchesClosedForm) {
  const io::Scene s = test::seed_scene();
  // Coarsest recommended step: t_c/20 of the fastest (lubricant) contact.
  const double dt = estimate_timestep(s, 1.0).stable_dt;
  for (const Partners& p : seed_partners()) {
    PairLaw law = make_pair_law(s, p.a, p.b);
    law.beta = 0.0;  // elastic
    law.restitution = 1.0;
    law.cohesion = 0.0;  // the Hertz closed forms have no SJKR pull
    const double r_eff = 1 / (1 / p.r_i + 1 / p.r_j), m_eff = 1 / (1 / p.m_i + 1 / p.m_j);
    for (double v : {0.01, 1.0}) {
      const ImpactResult r = normal_impact(law, p.r_i, p.r_j, p.m_i, p.m_j, v, dt);
      const double d_max = hertz_max_overlap(r_eff, m_eff, law.y_eff, v);
      EXPECT_NEAR(r.max_overlap / d_max, 1.0, 0.01) << p.name << " v=" << v;
      EXPECT_NEAR(r.max_force / hertz_max_force(r_eff, m_eff, law.y_eff, v), 1.0, 0.01)
          << p.name << " v=" << v;
      EXPECT_NEAR(r.contact_time / (2.9432 * d_max / v), 1.0, 0.01) << p.name << " v=" << v;
      EXPECT_NEAR(r.contact_time / (2.9432 * r.max_overlap / v), 1.0, 0.01) << p.name << " v=" << v;
      EXPECT_NEAR(r.restitution, 1.0, 0.01) << p.name << " v=" << v;
    }
  }
}

TEST(Collision, CalibratedRestitutionWithinOnePercentOverTwoDecades) {
  const io::Scene s = test::seed_scene();
  const double dt = seed_run_dt();
  for (const Partners& p : seed_partners()) {
    for (double e : {0.7, 0.3, 0.051}) {
      PairLaw law = make_pair_law(s, p.a, p.b);
      law.beta = restitution_beta(e);
      law.restitution = e;
      law.cohesion = 0.0;  // restitution is the dashpot's; SJKR pairs stick at these speeds
      const Calibration cal = calibrate_damping(law, p.r_i, p.r_j, p.m_i, p.m_j, dt);
      EXPECT_NEAR(cal.restitution_after, e, 1e-6 * e);
      for (double v : kSpeeds) {
        const double measured = normal_impact(law, p.r_i, p.r_j, p.m_i, p.m_j, v, dt).restitution;
        EXPECT_NEAR(measured / e, 1.0, 0.01) << p.name << " e=" << e << " v=" << v << " dt=" << dt;
      }
    }
  }
}

TEST(Collision, RestitutionAtThePapersTimeStep) {
  // dt = 1e-5 (paper, scene default), each pair with its Table 1 restitution,
  // calibrated. e >= 0.3 holds 1 %; lubricant-lubricant (e = 0.051, 43 steps per
  // contact at v = 1) only 3 %, the documented reason for restitution_dt.
  const io::Scene s = test::seed_scene();
  for (const Partners& p : seed_partners()) {
    PairLaw law = make_pair_law(s, p.a, p.b);
    law.cohesion = 0.0;
    calibrate_damping(law, p.r_i, p.r_j, p.m_i, p.m_j, 1e-5);
    const double tolerance = law.restitution < 0.25 ? 0.03 : 0.01;
    for (double v : kSpeeds) {
      const double measured = normal_impact(law, p.r_i, p.r_j, p.m_i, p.m_j, v, 1e-5).restitution;
      EXPECT_NEAR(measured / law.restitution, 1.0, tolerance) << p.name << " v=" << v;
    }
  }
}

TEST(Collision, CalibrationIgnoresCohesionAndRejectsHopelessSteps) {
  const io::Scene s = test::seed_scene();
  const double m_l = mean_particle(s, io::kLubricant).mass;
  PairLaw law = make_pair_law(s, io::kBulk, io::kLubricant);  // C = 8e4: a slow pair would stick
  const Calibration cal = calibrate_damping(law, 0.5, 0.05, 1.0, m_l, seed_run_dt());
  EXPECT_NEAR(cal.restitution_after, 0.3, 1e-6);
  EXPECT_EQ(law.cohesion, 8e4);
  EXPECT_EQ(law.damping_scale, cal.damping_scale);
  // One step per contact: velocity Verlet cannot resolve the impact at all.
  PairLaw coarse = make_pair_law(s, io::kLubricant, io::kLubricant);
  const double t_c = hertz_contact_time(0.025, m_l / 2, coarse.y_eff, kHertzCalibrationSpeed);
  EXPECT_THROW(calibrate_damping(coarse, 0.05, 0.05, m_l, m_l, t_c), std::runtime_error);
}

TEST(Collision, RestitutionAtEachPairsRecommendedStep) {
  // Each pair alone at dt = t_c(v = 1) / steps_per_contact(e): the step counts
  // behind TimestepReport::restitution_dt, calibrated as the engine does.
  const io::Scene s = test::seed_scene();
  for (const Partners& p : seed_partners()) {
    for (double e : {0.7, 0.3, 0.051}) {
      PairLaw law = make_pair_law(s, p.a, p.b);
      law.beta = restitution_beta(e);
      law.restitution = e;
      law.cohesion = 0.0;
      const double r_eff = 1 / (1 / p.r_i + 1 / p.r_j), m_eff = 1 / (1 / p.m_i + 1 / p.m_j);
      const double dt = hertz_contact_time(r_eff, m_eff, law.y_eff, 1.0) / steps_per_contact(e);
      calibrate_damping(law, p.r_i, p.r_j, p.m_i, p.m_j, dt);
      for (double v : kSpeeds) {
        const double measured = normal_impact(law, p.r_i, p.r_j, p.m_i, p.m_j, v, dt).restitution;
        EXPECT_NEAR(measured / e, 1.0, 0.01) << p.name << " e=" << e << " v=" << v;
      }
    }
  }
}

TEST(Collision, ClosedFormHertzDampingSufficesForEAboveEPointThree) {
  // The LIGGGHTS closed form alone (damping_scale 1) at 50 steps per contact.
  const io::Scene s = test::seed_scene();
  for (const Partners& p : seed_partners()) {
    for (double e : {0.7, 0.3}) {
      PairLaw law = make_pair_law(s, p.a, p.b);
      law.beta = restitution_beta(e);
      law.restitution = e;
      law.cohesion = 0.0;
      const double r_eff = 1 / (1 / p.r_i + 1 / p.r_j), m_eff = 1 / (1 / p.m_i + 1 / p.m_j);
      const double dt = hertz_contact_time(r_eff, m_eff, law.y_eff, 1.0) / 50;
      for (double v : kSpeeds) {
        const double measured = normal_impact(law, p.r_i, p.r_j, p.m_i, p.m_j, v, dt).restitution;
        EXPECT_NEAR(measured / e, 1.0, 0.01) << p.name << " e=" << e << " v=" << v;
      }
    }
  }
}

TEST(Collision, HertzStiffnessRestitutionFollowsTheImpactSpeed) {
  io::Scene s = test::seed_scene();
  s.normal_model = io::NormalModel::kHertzStiffness;
  const PairLaw law = make_pair_law(s, io::kBulk, io::kBulk);
  // Fine step: the fit is a continuum statement.
  const double dt = hertz_contact_time(0.25, 0.5, law.y_eff, 3.0) / 2000;
  // e(v) = f(eta_ref (v/v_ref)^{1/5}); eta_ref from f(eta_ref) = e at v_ref.
  double lo = 0, hi = 5;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (hertz_stiffness_restitution(mid) > 0.7 ? lo : hi) = mid;
  }
  const double eta_ref = 0.5 * (lo + hi);
  for (double v : {0.1, 1.0, 3.0}) {
    const double expected = hertz_stiffness_restitution(eta_ref * std::pow(v / s.reference_velocity, 0.2));
    const double measured = normal_impact(law, 0.5, 0.5, 1.0, 1.0, v, dt).restitution;
    EXPECT_NEAR(measured / expected, 1.0, 0.005) << "v=" << v;
  }
  // e depends on eta v^{1/5} only, so the independent example of dem-anchors 1.3
  // (k_n = 1e6, gamma_n fitted to e = 0.7 at v = 1) applies: e(0.1) = 0.797, e(3) = 0.643.
  EXPECT_NEAR(normal_impact(law, 0.5, 0.5, 1.0, 1.0, 0.1, dt).restitution, 0.797, 0.002);
  EXPECT_NEAR(normal_impact(law, 0.5, 0.5, 1.0, 1.0, 3.0, dt).restitution, 0.643, 0.002);
}

// --- Oblique impacts on a plane, Chung & Ooi (2011) test 4 style ----------------
// Nondimensional: R = 1, m = 1, |v| = 1; Al oxide (nu = 0.23) on a plane of the
// same material with doubled E (the benchmark's rigid plane); mu = 0.092, e = 0.98.
PairLaw chung_ooi_law(double friction, double restitution) {
  const double e_mod = 1e6, nu = 0.23;
  PairLaw law;
  law.y_eff = 1.0 / ((1 - nu * nu) / e_mod + (1 - nu * nu) / (2 * e_mod));
  law.g_eff = 1.0 / (2 * (2 - nu) * (1 + nu) / e_mod + 2 * (2 - nu) * (1 + nu) / (2 * e_mod));
  law.friction = friction;
  law.restitution = restitution;
  law.beta = restitution_beta(restitution);
  return law;
}

struct Rebound {
  Vec3 v, omega;
  double contact_point_vt;  // tangential velocity of the contact point after the impact
};

Rebound oblique_impact(const PairLaw& law, double v_n, double v_t, double steps_per_contact) {
  const double dt = hertz_contact_time(1.0, 1.0, law.y_eff, v_n) / steps_per_contact;
  Body ball;
  ball.radius = 1.0;
  ball.mass = 1.0;
  ball.x = Vec3(0, 0, 1.0);
  ball.v = Vec3(v_t, 0, -v_n);
  TwoBodySystem sys(law, ball, Plane{}, dt);
  bool touched = false;
  for (long k = 0; k < 10'000'000; ++k) {
    sys.step();
    touched = touched || sys.touching();
    if (touched && !sys.touching()) break;
  }
  const Body& b = sys.a();
  // Contact point velocity v + omega x (-R n), n = z.
  const Vec3 u = b.v + b.omega.cross(Vec3(0, 0, -b.radius));
  return {b.v, b.omega, u.x()};
}

TEST(Collision, ObliqueImpactGrossSlidingMatchesRigidBodyImpulse) {
  PairLaw law = chung_ooi_law(0.092, 0.98);
  calibrate_damping(law, 1.0, kInf, 1.0, kInf, hertz_contact_time(1.0, 1.0, law.y_eff, 1.0) / 50);
  // Sliding when tan(theta) >= (7/2) mu (1 + e) = 0.638 (dem-anchors 5.1).
  for (double theta_deg : {45.0, 60.0, 80.0}) {
    const double th = theta_deg * std::numbers::pi / 180;
    const double v_n = std::cos(th), v_t = std::sin(th);
    const Rebound r = oblique_impact(law, v_n, v_t, 50);
    const double dv_t = -0.092 * 1.98 * v_n;
    EXPECT_NEAR((r.v.x() - v_t) / dv_t, 1.0, 0.02) << theta_deg;
    // Spin about -y for a ball sliding along +x on a floor: omega_y = +2.5 mu (1+e) v_n / R.
    EXPECT_NEAR(r.omega.y() / (2.5 * 0.092 * 1.98 * v_n), 1.0, 0.02) << theta_deg;
  }
}

// Reference for the sticking regime: the continuous no-slip Mindlin-Hertz impact
// of a sphere on a plane (elastic), integrated with RK4 independently of the
// engine code. delta'' = -(4/3)(Y*/m) sqrt(R) delta^{3/2};
// the contact point's tangential displacement obeys xi'' = -(7/2)(k_t/m) xi with
// k_t = 8 G* sqrt(R delta) (the 7/2 = 1 + m R^2/I of a solid sphere).
double mindlin_no_slip_reversal(const PairLaw& law, double v_n, double u0) {
  const double h = hertz_contact_time(1.0, 1.0, law.y_eff, v_n) / 200000;
  std::array<double, 4> y = {0.0, v_n, 0.0, u0};  // delta, delta', xi, xi'
  const auto rhs = [&law](const std::array<double, 4>& s) {
    const double d = std::max(s[0], 0.0);
    return std::array<double, 4>{s[1], -(4.0 / 3.0) * law.y_eff * std::pow(d, 1.5), s[3],
                                 -3.5 * 8 * law.g_eff * std::sqrt(d) * s[2]};
  };
  for (long k = 0; k < 10'000'000; ++k) {
    std::array<double, 4> k1 = rhs(y), tmp{}, k2{}, k3{}, k4{};
    for (int i = 0; i < 4; ++i) tmp[i] = y[i] + 0.5 * h * k1[i];
    k2 = rhs(tmp);
    for (int i = 0; i < 4; ++i) tmp[i] = y[i] + 0.5 * h * k2[i];
    k3 = rhs(tmp);
    for (int i = 0; i < 4; ++i) tmp[i] = y[i] + h * k3[i];
    k4 = rhs(tmp);
    for (int i = 0; i < 4; ++i) y[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    if (k > 10 && y[0] <= 0.0) return y[3];
  }
  return std::nan("");
}

TEST(Collision, ObliqueImpactStickingFollowsMindlinAndReversesAtIntermediateAngles) {
  // Small angle, tan(2 deg) = 0.035 against mu = 0.092 (normalised incidence
  // Psi1 = 2(1-nu)/(2-nu) tan(theta)/(mu(1+e)) = 0.17 of Maw, Barber & Fawcett
  // 1976): the contact sticks and the tangential spring returns the contact
  // point's velocity (the rigid-body limit would stop it, u' = 0). Elastic here
  // (e = 1, no tangential damping) so the no-slip RK4 reference applies.
  const double small = 2.0 * std::numbers::pi / 180;
  const double v_n = std::cos(small), v_t = std::sin(small);
  const PairLaw elastic = chung_ooi_law(0.092, 1.0);
  const double u_ref = mindlin_no_slip_reversal(elastic, v_n, v_t);
  // Without any Coulomb limit the history spring reproduces the reference to
  // 0.5 % of u0 (velocity Verlet at 200 steps per contact, phase error ~1e-3).
  const Rebound no_slip = oblique_impact(chung_ooi_law(1e6, 1.0), v_n, v_t, 200);
  EXPECT_NEAR(no_slip.contact_point_vt / v_t, u_ref / v_t, 0.005);
  // With mu = 0.092 the cap mu F_n vanishes as delta -> 0 at both ends of the
  // contact, so some micro-slip always happens; at Psi1 = 0.17 it costs less
  // than 2 % of u0 (the tolerance).
  const Rebound sticking = oblique_impact(elastic, v_n, v_t, 200);
  EXPECT_NEAR(sticking.contact_point_vt / v_t, u_ref / v_t, 0.02);

  // Intermediate angles (Psi1 ~ 1-3, Chung & Ooi test 4 with mu = 0.092,
  // e = 0.98): micro-slip then re-stick reverses the contact point's
  // tangential velocity (negative rebound angle), as Maw et al. predict and
  // Kharaz et al. measured; gross sliding takes over above tan = 0.638.
  const PairLaw test4 = chung_ooi_law(0.092, 0.98);
  for (double deg : {15.0, 20.0, 25.0}) {
    const double th = deg * std::numbers::pi / 180;
    EXPECT_LT(oblique_impact(test4, std::cos(th), std::sin(th), 200).contact_point_vt, 0.0) << deg;
  }
  const double th = 2.0 * std::numbers::pi / 180;
  EXPECT_GT(oblique_impact(test4, std::cos(th), std::sin(th), 200).contact_point_vt, 0.0);
}

// --- Sphere on an incline (gravity tilted), dem-anchors 5.1 / PHYSICS.md --------
struct InclineRun {
  double acceleration;  // of the centre along the slope
  double slip;          // |v - omega R| / v at the end
};

InclineRun roll_down(const PairLaw& law, double theta_deg) {
  const double th = theta_deg * std::numbers::pi / 180;
  const Vec3 gravity(std::sin(th), 0, -std::cos(th));  // slope along +x, plane normal z
  // Start resting at the static Hertz overlap so no impact precedes the roll.
  const double static_overlap =
      std::pow(std::cos(th) / ((4.0 / 3.0) * law.y_eff * std::sqrt(0.5)), 2.0 / 3.0);
  Body ball;
  ball.radius = 0.5;
  ball.mass = 1.0;
  ball.x = Vec3(0, 0, 0.5 - static_overlap);
  const double dt = 1e-4;  // ~300 steps per normal vibration period of the resting contact
  TwoBodySystem sys(law, ball, Plane{}, dt, gravity);
  const long steps_start = 5000, steps_end = 20000;  // fit over t = 0.5 ... 2 tau
  double st = 0, sv = 0, stt = 0, stv = 0;
  for (long k = 1; k <= steps_end; ++k) {
    sys.step();
    EXPECT_TRUE(sys.touching());
    if (k >= steps_start) {
      const double t = sys.time(), v = sys.a().v.x();
      st += t, sv += v, stt += t * t, stv += t * v;
    }
  }
  const double n = steps_end - steps_start + 1;
  const double slope = (n * stv - st * sv) / (n * stt - st * st);
  const double v = sys.a().v.x();
  return {slope, std::abs(v - sys.a().omega.y() * 0.5) / v};
}

TEST(Collision, SphereOnInclineRollsOrSlides) {
  const io::Scene s = test::seed_scene();
  const PairLaw law = make_pair_law(s, io::kBulk, io::kBed);  // mu = 0.2: threshold tan = 0.7, 35 deg
  for (double theta : {10.0, 25.0}) {
    const InclineRun r = roll_down(law, theta);
    const double th = theta * std::numbers::pi / 180;
    EXPECT_NEAR(r.acceleration / (5.0 / 7.0 * std::sin(th)), 1.0, 0.01) << theta;
    EXPECT_LT(r.slip, 0.01) << theta;
  }
  for (double theta : {45.0, 60.0}) {
    const InclineRun r = roll_down(law, theta);
    const double th = theta * std::numbers::pi / 180;
    EXPECT_NEAR(r.acceleration / (std::sin(th) - 0.2 * std::cos(th)), 1.0, 0.01) << theta;
    EXPECT_GT(r.slip, 0.1) << theta;
  }
}

// --- SJKR cohesive equilibrium --------------------------------------------------
TEST(Collision, LubricantOnBulkSettlesAtSjkrEquilibrium) {
  const io::Scene s = test::seed_scene();
  const PairLaw law = make_pair_law(s, io::kLubricant, io::kBulk);
  const double r_l = 0.05, r_b = 0.5, m_l = mean_particle(s, io::kLubricant).mass;
  const double delta_eq = sjkr_equilibrium_overlap(law, r_l, r_b);
  Body lub, bulk;
  lub.radius = r_l;
  lub.mass = m_l;
  bulk.radius = r_b;
  bulk.mass = 1.0;
  lub.x = Vec3(0, 0, r_l + r_b - 0.5 * delta_eq);  // touching, at rest, no gravity
  TwoBodySystem sys(law, lub, bulk, 1e-6);
  for (int k = 0; k < 30000; ++k) {
    sys.step();
    ASSERT_TRUE(sys.touching()) << "cohesion should hold the pair, step " << k;
  }
  EXPECT_NEAR(sys.overlap() / delta_eq, 1.0, 0.01);
  EXPECT_LT(std::abs((sys.a().v - sys.b().v).z()), 1e-6);
  // The paper's "0.5 % of the radius" (of the lubricant) with Y = 9.25e6.
  EXPECT_NEAR(sys.overlap() / r_l, 0.005, 0.005 * 0.02);
}

}  // namespace
}  // namespace powderflow::sim
