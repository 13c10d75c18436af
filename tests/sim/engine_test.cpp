// Verification of the engine (sim/engine.h): energy conservation and its
// second-order convergence, periodic images, determinism for any thread
// count, checkpoint/restart equivalence, a short chute flow, stability errors.
#include "sim/engine.h"

#include <gtest/gtest.h>
#include <omp.h>

#include <array>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "sim/neighbor_list.h"
#include "sim/scene_builder.h"
#include "tests/sim/seed_scene.h"
#include "tests/sim/shots.h"

namespace powderflow::sim {
namespace {

using test::append_particles;
using test::lubricant_at;

// Elastic, frictionless, cohesionless, weightless spheres of d = 1, m = 1.
io::Scene elastic_scene(double dt) {
  io::Scene s = test::seed_scene();
  s.bulk.polydispersity = 0.0;
  s.lubricant.count = 0;
  s.number_ratio = 0.0;
  s.gravity = 0.0;
  s.bed_backing_wall = false;
  for (auto& row : s.pair) {
    for (auto& m : row) m = io::PairMaterial{0.0, 1.0, 0.0};
  }
  s.time_step = dt;
  s.check_every = 1000;
  return s;
}

// 50 spheres on a jittered lattice in a fully periodic 10^3 box, random velocities.
io::Frame gas(std::size_t n, std::uint32_t seed) {
  io::Frame f;
  f.box.lo = {0, 0, 0};
  f.box.hi = {10, 10, 10};
  f.box.periodic = {true, true, true};
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  f.particles.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    auto& a = f.particles;
    a.id[k] = static_cast<std::int64_t>(k);
    a.species[k] = io::kBulk;
    a.radius[k] = 0.5;
    a.mass[k] = 1.0;
    a.x[k] = 2.5 * static_cast<double>(k % 4) + 1.25 + 0.5 * u(rng);
    a.y[k] = 2.5 * static_cast<double>((k / 4) % 4) + 1.25 + 0.5 * u(rng);
    a.z[k] = 2.5 * static_cast<double>(k / 16) + 1.25 + 0.5 * u(rng);
    a.vx[k] = u(rng);
    a.vy[k] = u(rng);
    a.vz[k] = u(rng);
    a.wx[k] = a.wy[k] = a.wz[k] = 0.0;
  }
  return f;
}

// r_i + r_j - |x_i - x_j| (minimum image): > 0 when the pair overlaps.
double overlap_of(const Engine& e, std::size_t i, std::size_t j) {
  const Particles& p = e.particles();
  double d2 = 0.0;
  const double d[3] = {p.x[i] - p.x[j], p.y[i] - p.y[j], p.z[i] - p.z[j]};
  for (int a = 0; a < 3; ++a) {
    const double l = e.box().length(a);
    const double c = d[a] - l * std::round(d[a] / l);
    d2 += c * c;
  }
  return p.radius[i] + p.radius[j] - std::sqrt(d2);
}

// Kinetic energy plus the Hertz elastic energy (8/15) Y* sqrt(R*) delta^{5/2}
// of every overlapping pair (brute force, minimum image).
double total_energy(const Engine& e) {
  const Particles& p = e.particles();
  const double y_eff = e.law(io::kBulk, io::kBulk).y_eff;
  double u = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double overlap = overlap_of(e, i, j);
      if (overlap > 0) {
        const double r_eff = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
        u += 8.0 / 15.0 * y_eff * std::sqrt(r_eff) * std::pow(overlap, 2.5);
      }
    }
  }
  return e.kinetic_energy() + u;
}

struct Drift {
  double max_error = 0.0;    // over every step
  double final_error = 0.0;  // at the end
  std::size_t rebuilds = 0;
};

Drift energy_error(double dt, double duration) {
  omp_set_num_threads(1);
  Engine e(elastic_scene(dt), gas(50, 3));
  const double e0 = total_energy(e);
  Drift d;
  const auto steps = std::llround(duration / dt);
  for (long long k = 1; k <= steps; ++k) {
    e.step();
    d.max_error = std::max(d.max_error, std::abs(total_energy(e) - e0) / e0);
  }
  d.final_error = std::abs(total_energy(e) - e0) / e0;
  d.rebuilds = e.num_rebuilds();
  return d;
}

// deepest_overlap() is the deepest overlap of the last force evaluation over
// the smaller radius: here checked against the brute-force geometry after
// every step of a colliding gas (positions are those the forces were taken at).
TEST(EngineVerification, DeepestOverlapIsTheGeometrysDeepest) {
  omp_set_num_threads(1);
  Engine e(elastic_scene(2e-4), gas(50, 3));
  double seen = 0.0;
  for (int k = 0; k < 20000; ++k) {  // 4 tau: tens of collisions
    e.step();
    const Particles& p = e.particles();
    double deepest = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      for (std::size_t j = i + 1; j < p.size(); ++j)
        deepest = std::max(deepest, overlap_of(e, i, j) / std::min(p.radius[i], p.radius[j]));
    }
    ASSERT_NEAR(e.deepest_overlap(), deepest, 1e-12) << "step " << k;
    seen = std::max(seen, deepest);
  }
  EXPECT_GT(seen, 1e-3) << "the gas collided";
}

// Velocity Verlet conserves a shadow energy: the error of the true energy
// stays bounded (no drift over ~100 collisions) and scales as dt^2. The Hertz
// contact time at v ~ 1 is ~5e-3 tau, so dt = 2e-4 is ~25 steps per contact.
TEST(EngineVerification, ElasticGasConservesEnergyAtSecondOrder) {
  const double duration = 3.0;
  const Drift coarse = energy_error(2e-4, duration);
  const Drift medium = energy_error(1e-4, duration);
  const Drift fine = energy_error(5e-5, duration);
  std::cout << "max |E - E0|/E0: dt 2e-4 " << coarse.max_error << ", 1e-4 " << medium.max_error << ", 5e-5 "
            << fine.max_error << "; at the end " << coarse.final_error << ", " << medium.final_error << ", "
            << fine.final_error << " (ratios " << coarse.max_error / medium.max_error << ", "
            << medium.max_error / fine.max_error << "); rebuilds " << medium.rebuilds << "\n";
  EXPECT_GT(medium.rebuilds, 5u) << "the gas must move enough to exercise rebuilds";
  EXPECT_LT(coarse.max_error, 5e-4);
  const double r1 = coarse.max_error / medium.max_error, r2 = medium.max_error / fine.max_error;
  EXPECT_GT(r1, 3.0);
  EXPECT_LT(r1, 5.0);
  EXPECT_GT(r2, 3.0);
  EXPECT_LT(r2, 5.0);
}

// Two overlapping spheres with relative velocity and spin, once inside the
// box and once straddling a periodic boundary: the same forces and torques.
TEST(EngineVerification, PairAcrossEachPeriodicBoundaryFeelsTheSameForce) {
  io::Scene s = test::seed_scene();
  s.gravity = 0.0;
  s.bed_backing_wall = false;
  s.lubricant.count = 0;
  s.time_step = 1e-5;
  const auto make = [](double x0, double y0, double x1, double y1) {
    io::Frame f;
    f.box.lo = {0, 0, 0};
    f.box.hi = {5, 5, 5};
    f.box.periodic = {true, true, false};
    auto& a = f.particles;
    a.resize(2);
    for (int k = 0; k < 2; ++k) {
      a.id[k] = k;
      a.species[k] = io::kBulk;
      a.radius[k] = k == 0 ? 0.5 : 0.45;
      a.mass[k] = k == 0 ? 1.0 : 0.729;
      a.z[k] = 2.0 + 0.1 * k;
      a.vx[k] = k == 0 ? 0.3 : -0.2;
      a.vy[k] = k == 0 ? -0.1 : 0.4;
      a.vz[k] = 0.05 * k;
      a.wx[k] = 1.0 - k;
      a.wy[k] = 2.0 * k;
      a.wz[k] = -0.5;
    }
    a.x = {x0, x1};
    a.y = {y0, y1};
    return f;
  };
  // Inside: separation (0.9, 0.2, -0.1) from 1 to 0 is |d| = 0.927 < 0.95.
  const Engine inside(s, make(2.5, 2.5, 1.6, 2.3));
  const Engine across_x(s, make(0.3, 2.5, 4.4, 2.3));
  const Engine across_y(s, make(2.5, 0.1, 1.6, 4.9));
  const Engine across_corner(s, make(0.3, 0.1, 4.4, 4.9));
  const Particles& ref = inside.particles();
  ASSERT_GT(std::abs(ref.fx[0]), 1.0) << "the pair must be in contact";
  for (const Engine* e : {&across_x, &across_y, &across_corner}) {
    const Particles& p = e->particles();
    for (int k = 0; k < 2; ++k) {
      const double scale = std::abs(ref.fx[0]);
      EXPECT_NEAR(p.fx[k], ref.fx[k], 1e-12 * scale);
      EXPECT_NEAR(p.fy[k], ref.fy[k], 1e-12 * scale);
      EXPECT_NEAR(p.fz[k], ref.fz[k], 1e-12 * scale);
      EXPECT_NEAR(p.tx[k], ref.tx[k], 1e-12 * scale);
      EXPECT_NEAR(p.ty[k], ref.ty[k], 1e-12 * scale);
      EXPECT_NEAR(p.tz[k], ref.tz[k], 1e-12 * scale);
    }
  }
}

io::Scene sphere_on_the_wall_scene(double theta_deg) {
  io::Scene s = test::seed_scene();
  s.lubricant.count = 0;
  s.inclination_deg = theta_deg;
  s.time_step = 1e-4;
  return s;
}

// One bulk sphere (d = 1, m = 1) resting on the backing wall, rolling down the slope at v.
io::Frame sphere_on_the_wall(double v) {
  io::Frame f;
  f.box.lo = {0, 0, 0};
  f.box.hi = {5, 5, 5};
  auto& a = f.particles;
  a.resize(1);
  a.id[0] = 0;
  a.species[0] = io::kBulk;
  a.radius[0] = 0.5;
  a.mass[0] = 1.0;
  a.x[0] = a.y[0] = 2.5;
  a.z[0] = 0.5;
  a.vy[0] = a.vz[0] = a.wx[0] = a.wz[0] = 0.0;
  a.vx[0] = v;
  a.wy[0] = v / 0.5;
  return f;
}

// One bulk sphere on the backing wall (bulk-bed material, mu = 0.2): it rolls
// without slip at a = 5/7 g sin(theta) when tan(theta) < 7 mu / 2, and slides
// at a = g (sin(theta) - mu cos(theta)) beyond. Checks wall forces and torques.
TEST(EngineVerification, SphereOnTheBackingWallRollsOrSlides) {
  omp_set_num_threads(1);
  for (double theta_deg : {10.0, 45.0}) {
    Engine e(sphere_on_the_wall_scene(theta_deg), sphere_on_the_wall(0.0));
    for (int k = 0; k < 3000; ++k) e.step();  // the normal bounce decays
    const double v0 = e.particles().vx[0];
    for (int k = 0; k < 5000; ++k) e.step();
    const double accel = (e.particles().vx[0] - v0) / 0.5;
    const double th = theta_deg * std::numbers::pi / 180.0;
    const double expected =
        std::tan(th) < 3.5 * 0.2 ? 5.0 / 7.0 * std::sin(th) : std::sin(th) - 0.2 * std::cos(th);
    EXPECT_NEAR(accel, expected, 0.01 * expected) << theta_deg << " deg";
    if (theta_deg < 20.0) {
      // Rolling: the contact point v + w x (-r z) is at rest, i.e. v_x = r w_y.
      EXPECT_NEAR(e.particles().vx[0], 0.5 * e.particles().wy[0], 1e-3 * e.particles().vx[0]);
    }
  }
}

// Rolling friction through the wall path (CDT, M = mu_r N r against the spin):
// a rolling sphere obeys m a = m g sin(theta) - F, (2/5) m r^2 a / r = F r - mu_r N r,
// so a = (5/7) g (sin(theta) - mu_r cos(theta)); below tan(theta) = mu_r it stops and stays.
TEST(EngineVerification, RollingFrictionOnTheBackingWallSlowsARollingSphere) {
  omp_set_num_threads(1);
  const double mu_r = 0.1;
  for (double theta_deg : {10.0, 3.0}) {
    io::Scene s = sphere_on_the_wall_scene(theta_deg);
    s.pair[io::kBulk][io::kBed].rolling_friction = s.pair[io::kBed][io::kBulk].rolling_friction = mu_r;
    Engine e(s, sphere_on_the_wall(theta_deg < 5.0 ? 0.05 : 0.0));
    for (int k = 0; k < 3000; ++k) e.step();  // the normal bounce decays
    const double v0 = e.particles().vx[0];
    for (int k = 0; k < 2000; ++k) e.step();
    const double accel = (e.particles().vx[0] - v0) / 0.2;
    const double th = theta_deg * std::numbers::pi / 180.0;
    const double expected = 5.0 / 7.0 * (std::sin(th) - mu_r * std::cos(th));
    EXPECT_NEAR(accel, expected, 0.01 * std::abs(expected)) << theta_deg << " deg";
    EXPECT_NEAR(e.particles().vx[0], 0.5 * e.particles().wy[0], 1e-3 * std::abs(e.particles().vx[0]));
    if (expected < 0.0) {
      // Stopped at 1.5 tau (v_start / |a|): at rest within the CDT's one-step jitter.
      for (int k = 0; k < 20000; ++k) e.step();
      EXPECT_LT(std::abs(e.particles().vx[0]), 1e-3);
    }
  }
}

// Rolling friction through the pair path: two spheres held by cohesion in
// zero gravity, spinning like meshed gears (w_j = -w_i about an axis normal
// to the contact: the surfaces do not slide, so no tangential force). The CDT
// torque mu_r F_el R* slows each at mu_r F_el R* / I; F_el = k_n delta at the
// elastic-cohesive equilibrium.
TEST(EngineVerification, RollingFrictionBetweenTwoSpheresSlowsTheirRelativeSpin) {
  omp_set_num_threads(1);
  io::Scene s = elastic_scene(1e-5);
  const double c = 1e5, mu_r = 0.05, r = 0.5, r_eff = 0.25, w0 = 2.0;
  s.pair[io::kBulk][io::kBulk] = io::PairMaterial{0.3, 0.5, c, mu_r};
  // Equilibrium overlap: (4/3) Y* sqrt(R*) delta^{3/2} = C pi delta (2r - delta)(2r - delta)(4r - delta)/(4
  // d^2).
  const double y_eff = effective_youngs_modulus(s.youngs_modulus, s.poisson_ratio);
  const auto excess = [&](double delta) {
    const double d = 2 * r - delta;
    const double area =
        std::numbers::pi / 4 * delta * (2 * r - delta) * (2 * r - delta) * (4 * r - delta) / (d * d);
    return (4.0 / 3.0) * y_eff * std::sqrt(r_eff) * std::pow(delta, 1.5) - c * area;
  };
  double lo = 1e-9, hi = 0.1;
  for (int k = 0; k < 200; ++k) (excess(0.5 * (lo + hi)) < 0 ? lo : hi) = 0.5 * (lo + hi);
  const double delta = 0.5 * (lo + hi);
  const double f_elastic = (4.0 / 3.0) * y_eff * std::sqrt(r_eff) * std::pow(delta, 1.5);
  const double inertia = 0.4 * 1.0 * r * r;
  const double rate = mu_r * f_elastic * r_eff / inertia;

  io::Frame f = gas(2, 1);
  auto& a = f.particles;
  for (std::size_t k = 0; k < 2; ++k) {
    a.x[k] = 5.0 + (k == 0 ? 0.5 : -0.5) * (2 * r - delta);
    a.y[k] = a.z[k] = 5.0;
    a.vx[k] = a.vy[k] = a.vz[k] = a.wx[k] = a.wy[k] = 0.0;
    a.wz[k] = k == 0 ? w0 : -w0;
  }
  Engine e(s, f);
  const double t = 0.5 * w0 / rate;  // half way to a stop
  const auto steps = std::llround(t / 1e-5);
  for (long long k = 0; k < steps; ++k) e.step();
  const double elapsed = static_cast<double>(steps) * 1e-5;
  const Particles& p = e.particles();
  EXPECT_NEAR(p.wz[0], w0 - rate * elapsed, 1e-3 * w0);
  EXPECT_NEAR(p.wz[1], -(w0 - rate * elapsed), 1e-3 * w0);
  EXPECT_NEAR(p.vy[0], 0.0, 1e-6);  // no sliding force
}

// A tiny lubricated chute at the seed parameters (density reading).
io::Scene tiny_chute() {
  io::Scene s = test::seed_scene();
  s.length_x = 3.0;
  s.length_y = 3.0;
  s.bulk.count = 16;
  s.number_ratio = 30;
  s.lubricant.count = 480;
  s.time_step = 1e-5;
  s.check_every = 50;
  s.steady_window = 0.002;
  return s;
}

void expect_same_state(const io::Frame& a, const io::Frame& b) {
  const auto& p = a.particles;
  const auto& q = b.particles;
  EXPECT_EQ(a.step, b.step);
  for (auto field : {&io::ParticleArrays::x, &io::ParticleArrays::y, &io::ParticleArrays::z,
                     &io::ParticleArrays::vx, &io::ParticleArrays::vy, &io::ParticleArrays::vz,
                     &io::ParticleArrays::wx, &io::ParticleArrays::wy, &io::ParticleArrays::wz}) {
    EXPECT_TRUE(p.*field == q.*field) << "bitwise equal arrays";
  }
}

io::Frame run_tiny(int threads, std::int64_t settle, std::int64_t flow) {
  omp_set_num_threads(threads);
  const io::Scene s = tiny_chute();
  Engine e(s, build_chute(s));
  e.set_side_walls(true);
  for (std::int64_t k = 0; k < settle; ++k) e.step();
  e.start_flow();
  for (std::int64_t k = 0; k < flow; ++k) e.step();
  omp_set_num_threads(1);
  return e.frame();
}

TEST(EngineVerification, SameSeedGivesTheSameTrajectoryForAnyThreadCount) {
  const io::Frame one_a = run_tiny(1, 600, 600), one_b = run_tiny(1, 600, 600);
  expect_same_state(one_a, one_b);
  const io::Frame two_a = run_tiny(2, 600, 600), two_b = run_tiny(2, 600, 600);
  expect_same_state(two_a, two_b);
  // The gather sums each particle's pairs in a fixed order: 1 == 2 threads.
  expect_same_state(one_a, two_a);
  EXPECT_NE(one_a.particles.z, build_chute(tiny_chute()).particles.z) << "particles moved";
}

// Restart equivalence rests on this: the neighbour list's content and
// rebuild times do not change a single bit of the trajectory.
TEST(EngineVerification, RebuildTimingDoesNotChangeTheTrajectory) {
  omp_set_num_threads(1);
  const io::Scene s = tiny_chute();
  Engine a(s, build_chute(s)), b(s, build_chute(s));
  a.set_side_walls(true);
  b.set_side_walls(true);
  for (int k = 0; k < 800; ++k) {
    a.step();
    b.request_rebuild();
    b.step();
  }
  EXPECT_EQ(b.num_rebuilds(), 801u);
  EXPECT_LT(a.num_rebuilds(), 100u);
  expect_same_state(a.frame(), b.frame());
}

// A pair that separates clears its spring and force slots once (the pair pass
// skips pairs that stay apart), and a new list writes every slot once: a
// frictional, rolling-resisted gas with many collisions and re-collisions
// takes the same bits with the list rebuilt at every step (every separation
// then meets a new list) as with rebuilds when due.
TEST(EngineVerification, SeparatingPairsLeaveNoSpringOrTorqueBehind) {
  omp_set_num_threads(1);
  io::Scene s = elastic_scene(1e-4);
  for (auto& row : s.pair) {
    for (auto& m : row) m = io::PairMaterial{0.5, 0.6, 0.0, 0.2};
  }
  io::Frame dense = gas(64, 7);
  dense.box.hi = {6, 6, 6};
  for (std::size_t k = 0; k < dense.particles.size(); ++k) {
    auto& a = dense.particles;
    a.x[k] = 1.5 * static_cast<double>(k % 4) + 0.75;
    a.y[k] = 1.5 * static_cast<double>((k / 4) % 4) + 0.75;
    a.z[k] = 1.5 * static_cast<double>(k / 16) + 0.75;
    for (double* v : {&a.vx[k], &a.vy[k], &a.vz[k]}) *v *= 4.0;
  }
  Engine a(s, dense), b(s, dense);
  std::size_t most_contacts = 0;
  for (int k = 0; k < 6000; ++k) {
    a.step();
    b.request_rebuild();
    b.step();
    most_contacts = std::max(most_contacts, a.num_contacts());
  }
  EXPECT_GT(most_contacts, 3u) << "the gas must collide";
  EXPECT_LT(a.num_rebuilds(), 1000u);
  expect_same_state(a.frame(), b.frame());
}

// The rebuild test sees relative motion only (sim/neighbor_list.h): a gas
// drifting at 20x its thermal speed rebuilds about as often as without the
// drift, where a lab-frame test would rebuild far more often, and misses no
// pair: the same bits as rebuilding at every step.
TEST(EngineVerification, ADriftingGasRebuildsForItsRelativeMotionOnly) {
  omp_set_num_threads(1);
  const io::Scene s = elastic_scene(1e-4);
  io::Frame hot = gas(50, 3);  // hot enough for collisions within the 0.4 tau below
  for (auto* v : {&hot.particles.vx, &hot.particles.vy, &hot.particles.vz}) {
    for (double& c : *v) c *= 5.0;
  }
  io::Frame drifting = hot;
  for (double& v : drifting.particles.vx) v += 60.0;
  Engine undrifted(s, hot), a(s, drifting), b(s, drifting);
  for (int k = 0; k < 4000; ++k) {
    undrifted.step();
    a.step();
    b.request_rebuild();
    b.step();
  }
  std::cout << "rebuilds: without the drift " << undrifted.num_rebuilds() << ", drifting " << a.num_rebuilds()
            << "\n";
  expect_same_state(a.frame(), b.frame());
  EXPECT_GT(undrifted.num_rebuilds(), 3u) << "the gas must move enough to exercise rebuilds";
  EXPECT_LE(a.num_rebuilds(), undrifted.num_rebuilds() + 2);
  // A lab-frame test rebuilds once per half skin of drift.
  const double lab_frame = 60.0 * 4000 * 1e-4 / (0.5 * kSkinFraction * 1.0);
  EXPECT_LT(static_cast<double>(a.num_rebuilds()), 0.5 * lab_frame);
}

// The skin gives way to the minimum image in a small periodic box: the
// cut-off 2 r_max + skin must stay below half the box.
TEST(EngineVerification, ASmallBoxShrinksTheSkinToFit) {
  const io::Scene s = elastic_scene(1e-4);
  io::Frame roomy = gas(8, 5), small = roomy;
  small.box.hi = {2.6, 2.6, 2.6};
  for (std::size_t k = 0; k < small.particles.size(); ++k) {
    small.particles.x[k] = 0.3 + 1.3 * static_cast<double>(k % 2);
    small.particles.y[k] = 0.3 + 1.3 * static_cast<double>((k / 2) % 2);
    small.particles.z[k] = 0.3 + 1.3 * static_cast<double>(k / 4);
  }
  EXPECT_DOUBLE_EQ(Engine(s, roomy).skin(), kSkinFraction * 1.0);
  Engine e(s, small);
  EXPECT_LT(1.0 + e.skin(), 1.3) << "cut-off below half the box";
  EXPECT_GE(e.skin(), kMinSkinFraction * 1.0);
  for (int k = 0; k < 100; ++k) e.step();
  small.box.hi = {2.1, 2.1, 2.1};
  EXPECT_THROW(Engine(s, small), std::runtime_error) << "too small even for the least skin";
}

// Storage is re-sorted along a Morton curve at rebuilds; pair orientation and
// every sum follow the particles' ranks, so no bit depends on storage order.
TEST(EngineVerification, StorageReorderingDoesNotChangeTheTrajectory) {
  omp_set_num_threads(1);
  const io::Scene s = tiny_chute();
  const io::Frame start = build_chute(s);
  Engine fixed_order(s, start), resorted(s, start);
  fixed_order.set_storage_reordering(false);
  resorted.set_storage_reordering(true, 1);  // at every rebuild, which is every step
  fixed_order.set_side_walls(true);
  resorted.set_side_walls(true);
  for (int k = 0; k < 800; ++k) {
    if (k == 500) {
      fixed_order.start_flow();
      resorted.start_flow();
    }
    fixed_order.step();
    resorted.request_rebuild();
    resorted.step();
  }
  const auto& ranks = resorted.particles().rank;
  std::size_t moved = 0;
  for (std::size_t i = 0; i < ranks.size(); ++i) moved += ranks[i] != i;
  EXPECT_GT(moved, ranks.size() / 2) << "storage order must really differ from the initial order";
  for (std::size_t i = 0; i < ranks.size(); ++i) ASSERT_EQ(fixed_order.particles().rank[i], i) << "back in rank order";
  expect_same_state(fixed_order.frame(), resorted.frame());
  EXPECT_EQ(fixed_order.frame().particles.id, start.particles.id) << "frames keep the initial order";
  EXPECT_EQ(resorted.frame().particles.id, start.particles.id);
  EXPECT_EQ(fixed_order.kinetic_energy(), resorted.kinetic_energy());
  const io::Checkpoint a = fixed_order.checkpoint(), b = resorted.checkpoint();
  EXPECT_GT(a.history.size(), 10u);
  EXPECT_EQ(a.history.id_i, b.history.id_i) << "checkpoints list springs in id order";
  EXPECT_EQ(a.history.id_j, b.history.id_j);
  EXPECT_EQ(a.history.sx, b.history.sx);
  EXPECT_EQ(a.engine_state, b.engine_state);
}

TEST(EngineVerification, RestartFromACheckpointContinuesBitwise) {
  omp_set_num_threads(1);
  const io::Scene s = tiny_chute();
  Engine a(s, build_chute(s));
  a.set_side_walls(true);
  for (int k = 0; k < 500; ++k) a.step();
  a.start_flow();
  for (int k = 0; k < 300; ++k) a.step();
  const io::Checkpoint cp = a.checkpoint();
  EXPECT_GT(cp.history.size(), 10u) << "the checkpoint must carry contact springs";
  for (int k = 0; k < 700; ++k) a.step();

  Engine b = Engine::from_checkpoint(s, cp);
  EXPECT_EQ(b.step_count(), 300);
  for (int k = 0; k < 700; ++k) b.step();
  expect_same_state(a.frame(), b.frame());
  EXPECT_EQ(a.steady_state_time(), b.steady_state_time());
}

// Checkpoints written before the recycled count (engine state version 2) and
// before the clock origin (version 1, neither line) still continue bitwise.
TEST(EngineVerification, OlderCheckpointsStillContinueBitwise) {
  omp_set_num_threads(1);
  const io::Scene s = tiny_chute();
  Engine a(s, build_chute(s));
  a.start_flow();
  for (int k = 0; k < 200; ++k) a.step();
  const io::Checkpoint current = a.checkpoint();
  ASSERT_EQ(current.engine_state.find("powderflow-engine-state 3\n"), 0u);
  const auto without = [](std::string state, const std::string& key) {
    const auto at = state.find("\n" + key + " ");
    EXPECT_NE(at, std::string::npos) << key;
    if (at != std::string::npos) state.erase(at + 1, state.find('\n', at + 1) - at);
    return state;
  };
  const auto as_version = [](std::string state, char v) {
    state[std::string("powderflow-engine-state ").size()] = v;
    return state;
  };
  io::Checkpoint v2 = current, v1 = current;
  v2.engine_state = as_version(without(current.engine_state, "recycled"), '2');
  v1.engine_state = as_version(without(v2.engine_state, "clock_origin"), '1');
  for (int k = 0; k < 300; ++k) a.step();
  for (const io::Checkpoint* cp : {&v2, &v1}) {
    Engine b = Engine::from_checkpoint(s, *cp);
    for (int k = 0; k < 300; ++k) b.step();
    expect_same_state(a.frame(), b.frame());
    EXPECT_EQ(a.time(), b.time());
    EXPECT_EQ(b.num_recycled(), 0u);
  }
  io::Checkpoint v4 = current;
  v4.engine_state = as_version(current.engine_state, '4');
  EXPECT_THROW(Engine::from_checkpoint(s, v4), std::runtime_error);
  io::Checkpoint v3_without = current;
  v3_without.engine_state = without(current.engine_state, "recycled");
  EXPECT_THROW(Engine::from_checkpoint(s, v3_without), std::runtime_error)
      << "version 3 needs its recycled line";
}

// A 3 x 3 bed without the backing wall and gravity straight down.
io::Scene bare_bed_scene() {
  io::Scene s = test::seed_scene();
  s.length_x = s.length_y = 3.0;
  s.inclination_deg = 0.0;
  s.bed_backing_wall = false;
  s.time_step = 1e-5;
  return s;
}

// The 3 x 3 bed of bare_bed_scene() (centres at z = 0, ((i+1/2), (j+1/2)))
// plus `extra` particles, appended in order.
io::Frame bare_bed_with(const io::Frame& extra) {
  io::Frame f;
  f.box.lo = {0, 0, 0};
  f.box.hi = {3, 3, 1};
  auto& a = f.particles;
  a.resize(9);
  for (std::size_t k = 0; k < 9; ++k) {
    a.id[k] = static_cast<std::int64_t>(k);
    a.species[k] = io::kBed;
    a.radius[k] = 0.5;
    a.mass[k] = 1.0;
    a.x[k] = 0.5 + static_cast<double>(k % 3);
    a.y[k] = 0.5 + static_cast<double>(k / 3);
    a.z[k] = a.vx[k] = a.vy[k] = a.vz[k] = a.wx[k] = a.wy[k] = a.wz[k] = 0.0;
  }
  append_particles(f, extra);
  return f;
}

// Two lubricant spheres fall through the same hole of the bed (centre (1, 1),
// radius 0.207), the faster one below: it crosses the drain plane first and
// is frozen there; the other falls through the spot where it froze (0.02
// apart, so a contact would push it sideways) and is frozen in turn. Until then both
// fall freely: z = z0 + v0 t - g t^2 / 2.
TEST(EngineDrain, ParticlesFallingOutOfTheChuteLeaveTheRunWhereTheyCross) {
  omp_set_num_threads(1);
  const io::Scene s = bare_bed_scene();
  Engine e(s, bare_bed_with(lubricant_at({{1.0, 1.0, 0.2, 0.0}, {1.02, 1.0, -0.2, -2.0}})));
  const std::size_t slow = 9, fast = 10;  // after the 9 bed spheres
  const double plane = -0.5 - s.bed_drain_depth;
  EXPECT_DOUBLE_EQ(e.drain_height(), plane);
  const double dt = s.time_step;
  const double t_fast = -2.0 + std::sqrt(4.0 + 2.0 * 1.3);  // -0.2 - 2 t - t^2/2 = -1.5
  const double t_slow = std::sqrt(2.0 * 1.7);               // 0.2 - t^2/2 = -1.5
  const auto state = [&e](std::size_t k) {
    const io::Frame f = e.frame();
    return std::array<double, 3>{f.particles.x[k], f.particles.z[k], f.particles.vz[k]};
  };
  while (e.time() < t_fast - 2 * dt) e.step();
  EXPECT_EQ(e.num_drained(), 0u);
  EXPECT_NEAR(state(fast)[1], -0.2 - 2.0 * e.time() - 0.5 * e.time() * e.time(), 1e-6);
  while (e.time() < t_fast + 2 * dt) e.step();
  ASSERT_EQ(e.num_drained(), 1u);
  const auto frozen = state(fast);
  EXPECT_EQ(frozen[2], 0.0) << "frozen";
  EXPECT_LT(frozen[1], plane);
  EXPECT_GT(frozen[1], plane - 3.0 * (2.0 + t_fast) * dt) << "where it crossed";

  // A checkpoint taken now continues bitwise, the drained particle included.
  const io::Checkpoint cp = e.checkpoint();
  while (e.time() < t_slow + 2 * dt) e.step();
  EXPECT_EQ(e.num_drained(), 2u);
  EXPECT_EQ(state(fast), frozen) << "stays where it froze";
  const auto slow_end = state(slow);
  EXPECT_EQ(slow_end[0], 1.0) << "fell through the frozen one without touching it";
  EXPECT_LT(slow_end[1], plane);
  EXPECT_GT(slow_end[1], plane - 3.0 * t_slow * dt);
  EXPECT_EQ(slow_end[2], 0.0);
  for (std::size_t q = 0; q < e.neighbors().num_pairs(); ++q) {
    for (const std::uint32_t i : {e.neighbors().first[q], e.neighbors().second[q]}) {
      EXPECT_EQ(e.particles().drained[i], 0) << "a drained particle in the pair list";
    }
  }
  Engine b = Engine::from_checkpoint(s, cp);
  EXPECT_EQ(b.num_drained(), 1u);
  while (b.step_count() < e.step_count()) b.step();
  expect_same_state(e.frame(), b.frame());
  EXPECT_EQ(b.num_drained(), 2u);
}

// tiny_chute() without the backing wall, its drain plane at the bed's bottom.
io::Scene tiny_chute_draining_at_the_bed() {
  io::Scene s = tiny_chute();
  s.bed_backing_wall = false;
  s.bed_drain_depth = 0.0;
  return s;
}

// Draining only removes what has left the chute: everything still above the
// drain plane moves exactly (bit for bit) as in a run where nothing drains.
// A tiny lubricated fill on the bare bed, plus lubricant shot down through
// four holes.
TEST(EngineDrain, DrainingChangesNothingAboveTheBed) {
  omp_set_num_threads(1);
  io::Scene s = tiny_chute_draining_at_the_bed();
  io::Frame start = build_chute(s);
  append_particles(
      start,
      lubricant_at(
          {{1.0, 1.0, 0.0, -20.0}, {2.0, 1.0, 0.0, -20.0}, {1.0, 2.0, 0.0, -25.0}, {2.0, 2.0, 0.0, -30.0}}));
  io::Scene never = s;
  never.bed_drain_depth = 1e6;
  Engine draining(s, start), falling(never, start);
  draining.start_flow();
  falling.start_flow();
  for (int k = 0; k < 4000; ++k) {  // 0.04 tau: the shots pass z = -0.5 by 0.025 tau
    draining.step();
    falling.step();
  }
  EXPECT_GE(draining.num_drained(), 4u);
  EXPECT_EQ(falling.num_drained(), 0u);
  const io::Frame a = draining.frame(), b = falling.frame();
  std::size_t compared = 0;
  for (std::size_t k = 0; k < a.particles.size(); ++k) {
    if (a.particles.z[k] < draining.drain_height()) {
      EXPECT_EQ(a.particles.vz[k], 0.0);
      EXPECT_LT(b.particles.z[k], a.particles.z[k]) << "in the other run it keeps falling";
      continue;
    }
    ++compared;
    for (auto field : {&io::ParticleArrays::x, &io::ParticleArrays::y, &io::ParticleArrays::z,
                       &io::ParticleArrays::vx, &io::ParticleArrays::vy, &io::ParticleArrays::vz,
                       &io::ParticleArrays::wx, &io::ParticleArrays::wy, &io::ParticleArrays::wz}) {
      ASSERT_EQ((a.particles.*field)[k], (b.particles.*field)[k]) << "particle " << k;
    }
  }
  EXPECT_GT(compared, 400u);
}

// The highest top (z + r) of everything in the chute but particle `skip`.
double highest_top(const Engine& e, std::size_t skip) {
  const io::Frame f = e.frame();
  double top = -1e300;
  for (std::size_t k = 0; k < f.particles.size(); ++k) {
    if (k != skip && f.particles.z[k] >= e.drain_height())
      top = std::max(top, f.particles.z[k] + f.particles.radius[k]);
  }
  return top;
}

// bed.drain = recycle: the two spheres of the test above, with a bulk sphere
// resting on the bed. The fast one crosses the drain plane and re-enters at
// rest, its centre two radii above the highest top in the chute (the bulk
// sphere's), inside the box; from there it falls freely, z = z0 - g t^2 / 2
// (plus the half kick of its first step), until it lands. Nothing is ever below the plane, nothing is frozen,
// and a checkpoint carries the count.
TEST(EngineDrain, RecycledParticlesReenterAtRestAboveTheFlow) {
  omp_set_num_threads(1);
  io::Scene s = bare_bed_scene();
  s.bed_drain = io::DrainFate::kRecycle;
  io::Frame start = bare_bed_with(lubricant_at({{1.0, 1.0, 0.2, 0.0}, {1.02, 1.0, -0.2, -2.0}}));
  io::Frame bulk = lubricant_at({{2.0, 2.0, 0.75, 0.0}});
  bulk.particles.species[0] = io::kBulk;
  bulk.particles.radius[0] = 0.5;
  bulk.particles.mass[0] = 1.0;
  append_particles(start, bulk);
  Engine e(s, start);
  const std::size_t slow = 9, fast = 10;
  const double dt = s.time_step;
  const double t_fast = -2.0 + std::sqrt(4.0 + 2.0 * 1.3);
  const auto ends_above_the_plane = [&e] {
    const io::Frame f = e.frame();
    return *std::min_element(f.particles.z.begin(), f.particles.z.end()) >= e.drain_height();
  };
  while (e.num_recycled() == 0 && e.time() < t_fast + 2 * dt) {
    e.step();
    ASSERT_TRUE(ends_above_the_plane()) << "at t = " << e.time();
  }
  ASSERT_EQ(e.num_recycled(), 1u);
  EXPECT_GT(e.time(), t_fast - 2 * dt);
  EXPECT_EQ(e.num_drained(), 0u);
  io::Frame f = e.frame();
  const double z0 = f.particles.z[fast];
  EXPECT_EQ(z0, highest_top(e, fast) + 2 * 0.05) << "two radii above the highest top";
  EXPECT_GT(highest_top(e, fast), 1.2) << "the bulk sphere's, resting on the bed";
  EXPECT_GE(f.particles.x[fast], 0.0);
  EXPECT_LT(f.particles.x[fast], 3.0);
  EXPECT_GE(f.particles.y[fast], 0.0);
  EXPECT_LT(f.particles.y[fast], 3.0);
  EXPECT_FALSE(f.particles.x[fast] == 1.02 && f.particles.y[fast] == 1.0) << "moved to a new (x, y)";
  EXPECT_EQ(f.particles.vx[fast], 0.0);
  EXPECT_DOUBLE_EQ(f.particles.vz[fast], -0.5 * dt) << "at rest, then the step's second half kick";

  const io::Checkpoint cp = e.checkpoint();
  const double t0 = e.time();
  while (e.time() < t0 + 0.2) e.step();
  f = e.frame();
  const double t = e.time() - t0;
  // Velocity Verlet from rest, the first half kick in the step that placed it.
  EXPECT_NEAR(f.particles.z[fast], z0 - 0.5 * t * (t + dt), 1e-9) << "free fall from rest";

  const double t_slow = std::sqrt(2.0 * 1.7);
  while (e.time() < t_slow + 2 * dt) {
    e.step();
    ASSERT_TRUE(ends_above_the_plane()) << "at t = " << e.time();
  }
  EXPECT_EQ(e.num_recycled(), 2u);
  EXPECT_EQ(e.num_drained(), 0u);
  EXPECT_GT(e.frame().particles.z[slow], 0.5) << "the slow one re-entered too";
  Engine b = Engine::from_checkpoint(s, cp);
  EXPECT_EQ(b.num_recycled(), 1u);
  while (b.step_count() < e.step_count()) b.step();
  expect_same_state(e.frame(), b.frame());
  EXPECT_EQ(b.num_recycled(), 2u);
}

// While the filling's side walls stand (x = 0 and x = Lx hold the material),
// a recycled particle re-enters between them, clear of both: a draw over the
// whole period puts one in 30 inside a wall (the rough bed's N_r = 300 with
// recycling stopped at 2.1 tau of filling, a lubricant sphere 0.93 r into one).
// 400 lubricant spheres start just above the drain plane, falling fast, and
// all cross it and re-enter in the first step.
TEST(EngineDrain, RecycledParticlesReenterBetweenTheFillingsSideWalls) {
  omp_set_num_threads(1);
  io::Scene s = bare_bed_scene();
  s.bed_drain = io::DrainFate::kRecycle;
  std::vector<std::array<double, 4>> falling;
  const double z = -0.5 - s.bed_drain_depth + 1e-4;
  for (int i = 0; i < 20; ++i) {
    for (int j = 0; j < 20; ++j) falling.push_back({0.075 + 0.15 * i, 0.075 + 0.15 * j, z, -20.0});
  }
  Engine e(s, bare_bed_with(lubricant_at(falling)));
  e.set_side_walls(true);
  e.step();
  ASSERT_EQ(e.num_recycled(), falling.size());
  const io::Frame f = e.frame();
  for (std::size_t k = 9; k < f.particles.size(); ++k) {
    const double r = f.particles.radius[k];
    ASSERT_GE(f.particles.x[k], r) << "particle " << k << " inside the wall at x = 0";
    ASSERT_LE(f.particles.x[k], 3.0 - r) << "particle " << k << " inside the wall at x = 3";
    ASSERT_GT(f.particles.z[k], 0.5) << "above the bed";
    for (std::size_t m = 9; m < k; ++m) {  // set down side by side, or lifted clear of each other
      const double dx = minimum_image(f.particles.x[k] - f.particles.x[m], 3.0, true);
      const double dy = minimum_image(f.particles.y[k] - f.particles.y[m], 3.0, true);
      const double dz = f.particles.z[k] - f.particles.z[m];
      ASSERT_GE(dx * dx + dy * dy + dz * dz, 0.1 * 0.1 * (1 - 1e-12))
          << "particles " << m << " and " << k << " overlap";
    }
  }
}

// Two shots cross the plane in the same step and re-enter one above the
// other; the order is by rank, so storage order changes no bit.
TEST(EngineDrain, RecyclingDoesNotDependOnStorageOrder) {
  omp_set_num_threads(1);
  io::Scene s = tiny_chute_draining_at_the_bed();
  s.bed_drain = io::DrainFate::kRecycle;
  io::Frame start = build_chute(s);
  // The first two cross together; along the Morton curve the later rank comes first.
  append_particles(start,
                   lubricant_at({{2.0, 2.0, 0.0, -20.0}, {1.0, 1.0, 0.0, -20.0}, {1.0, 2.0, 0.0, -25.0}}));
  Engine fixed_order(s, start), resorted(s, start);
  fixed_order.set_storage_reordering(false);
  resorted.set_storage_reordering(true, 1);
  fixed_order.start_flow();
  resorted.start_flow();
  for (int k = 0; k < 4000; ++k) {
    fixed_order.step();
    resorted.request_rebuild();
    resorted.step();
  }
  EXPECT_GE(fixed_order.num_recycled(), 3u);
  EXPECT_EQ(fixed_order.num_recycled(), resorted.num_recycled());
  EXPECT_EQ(fixed_order.num_drained(), 0u);
  expect_same_state(fixed_order.frame(), resorted.frame());
  const io::Frame f = fixed_order.frame();
  const std::size_t a = f.particles.size() - 3, b = a + 1;
  EXPECT_EQ(f.particles.z[b], f.particles.z[a]) << "the pair that crossed together was set down at one "
                                                   "height, two radii above the flow, and fell alike";
}

// The flow's top, for a re-entry, is that of the particles touching another:
// a lubricant sphere in flight far above (z = 10) does not lift it, and the
// fast sphere of the test above re-enters two radii above the resting bulk
// sphere. (Counting everything, each re-entry went above the last, still
// falling: the rough bed's N_r = 300 built a column up to z = 262.) Then the
// same run with a second sphere in flight exactly where the first run set it
// down: it goes just above that one (its centre r_f + r over the flyer's),
// clear of everything.
TEST(EngineDrain, ARecycledParticleReentersAboveTheFlowNotAboveWhatIsInFlight) {
  omp_set_num_threads(1);
  io::Scene s = bare_bed_scene();
  s.bed_drain = io::DrainFate::kRecycle;
  const auto start = [](double flyer_x, double flyer_y, double flyer_z) {
    io::Frame f = bare_bed_with(lubricant_at({{1.02, 1.0, -0.2, -2.0}}));
    // Dropped 1e-4 onto the four bed spheres around (2, 2): it has stopped bouncing long before the crossing.
    io::Frame bulk = lubricant_at({{2.0, 2.0, std::sqrt(0.5) + 1e-4, 0.0}});
    bulk.particles.species[0] = io::kBulk;
    bulk.particles.radius[0] = 0.5;
    bulk.particles.mass[0] = 1.0;
    append_particles(f, bulk);
    append_particles(f, lubricant_at({{flyer_x, flyer_y, flyer_z, 0.0}}));
    return f;
  };
  const std::size_t fast = 9, resting = 10, flyer = 11;
  const auto run_to_reentry = [&s](Engine& e) {
    while (e.num_recycled() == 0 && e.time() < 1.0) e.step();
    ASSERT_EQ(e.num_recycled(), 1u);
  };
  Engine high(s, start(1.5, 1.5, 10.0));
  run_to_reentry(high);
  const io::Frame a = high.frame();
  const double flow_top = a.particles.z[resting] + 0.5;
  EXPECT_NEAR(flow_top, std::sqrt(0.5) + 0.5, 1e-4) << "resting on the bed";
  EXPECT_GT(a.particles.z[flyer], 9.0) << "still in flight";
  EXPECT_EQ(a.particles.z[fast], flow_top + 2 * 0.05)
      << "two radii above the resting sphere, not above the flyer";

  // The flyer falls from rest for the run's time t: start it g t^2 / 2 higher.
  const double t = high.time();
  Engine blocked(s, start(a.particles.x[fast], a.particles.y[fast], a.particles.z[fast] + 0.5 * t * t));
  run_to_reentry(blocked);
  EXPECT_EQ(blocked.step_count(), high.step_count()) << "the same crossing";
  const io::Frame b = blocked.frame();
  EXPECT_EQ(b.particles.x[fast], a.particles.x[fast]) << "the same draw";
  EXPECT_EQ(b.particles.y[fast], a.particles.y[fast]);
  EXPECT_LT(std::abs(b.particles.z[flyer] - a.particles.z[fast]), 0.01) << "the flyer sits on the spot";
  EXPECT_EQ(b.particles.z[fast], b.particles.z[flyer] + 0.05 + 0.05) << "just above the flyer";
  for (std::size_t k = 0; k < b.particles.size(); ++k) {
    if (k == fast) continue;
    const double dx = b.particles.x[k] - b.particles.x[fast], dy = b.particles.y[k] - b.particles.y[fast],
                 dz = b.particles.z[k] - b.particles.z[fast];
    EXPECT_GE(std::sqrt(dx * dx + dy * dy + dz * dz), b.particles.radius[k] + 0.05 - 1e-12)
        << "overlaps " << k;
  }
}

// Bulk only, 4 x 4 box, 40 spheres: after filling, the layer accelerates
// down-slope from rest and stays inside the periodic box, above the bed.
TEST(EngineVerification, ChuteFlowsDownSlopeAndNothingEscapes) {
  io::Scene s = test::seed_scene();
  s.length_x = 4.0;
  s.length_y = 4.0;
  s.bulk.count = 40;
  s.lubricant.count = 0;
  s.number_ratio = 0.0;
  s.time_step = 1e-4;
  omp_set_num_threads(1);
  const io::Frame initial = build_chute(s);
  Engine e(s, initial);
  e.set_side_walls(true);
  for (int k = 0; k < 20000; ++k) e.step();
  e.start_flow();
  const auto mean_vx = [](const Engine& eng) {
    const Particles& p = eng.particles();
    double sum = 0.0;
    int n = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.species[i] != io::kBulk) continue;
      sum += p.vx[i];
      ++n;
    }
    return sum / n;
  };
  const double v_start = mean_vx(e);
  EXPECT_LT(std::abs(v_start), 0.05) << "settled inside the walls";
  std::vector<double> v;
  for (int block = 0; block < 4; ++block) {
    for (int k = 0; k < 2500; ++k) e.step();
    v.push_back(mean_vx(e));
  }
  std::cout << "mean v_x at t = 0.25, 0.5, 0.75, 1.0 tau: " << v[0] << " " << v[1] << " " << v[2] << " "
            << v[3] << "\n";
  EXPECT_GT(v[0], 0.0);
  for (std::size_t k = 1; k < v.size(); ++k) EXPECT_GT(v[k], v[k - 1]) << "accelerating from rest";
  const Particles& p = e.particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_GE(p.x[i], 0.0);
    EXPECT_LT(p.x[i], 4.0);
    EXPECT_GE(p.y[i], 0.0);
    EXPECT_LT(p.y[i], 4.0);
    if (p.species[i] != io::kBed) {
      EXPECT_GT(p.z[i], 0.0);
    }
  }
}

TEST(EngineVerification, TenTimesTooLargeTimeStepStopsWithAClearError) {
  omp_set_num_threads(1);
  io::Scene s = tiny_chute();
  const double stable = Engine(s, build_chute(s)).timestep_report().stable_dt;
  s.time_step = 10.0 * stable;
  Engine e(s, build_chute(s));
  e.set_side_walls(true);
  try {
    for (int k = 0; k < 200000; ++k) e.step();
    FAIL() << "no instability detected at dt = " << s.time_step;
  } catch (const StabilityError& err) {
    const std::string what = err.what();
    std::cout << what << "\n";
    EXPECT_NE(what.find(err.pair()), std::string::npos);
    EXPECT_NE(what.find("suggested stable time step"), std::string::npos);
    EXPECT_NE(what.find("particle id"), std::string::npos);
    EXPECT_LT(err.suggested_dt(), s.time_step / 3.0);
    EXPECT_GT(err.suggested_dt(), 0.0);
  }
}

// An overlap limit below the lubricant's resting overlap (0.5 % of its
// radius) trips at once at a step that resolves the contact: the error names
// the limit and says when to raise it rather than shrink the step.
TEST(EngineVerification, AnOverlapAboveTheLimitNamesTheLimitAsTheWayOut) {
  omp_set_num_threads(1);
  io::Scene s = tiny_chute();
  s.max_overlap = 1e-3;
  const io::Frame start = build_chute(s);
  try {
    Engine e(s, start);  // the initial force pass already checks
    for (int k = 0; k < 100; ++k) e.step();
    FAIL() << "an overlap of 0.5 % passed a 0.1 % limit";
  } catch (const StabilityError& err) {
    const std::string what = err.what();
    EXPECT_NE(what.find("exceeds run.max_overlap = 0.001"), std::string::npos) << what;
    EXPECT_NE(what.find("raise run.max_overlap"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace powderflow::sim
