#include "sim/engine.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <numbers>
#include <sstream>
#include <type_traits>
#include <utility>

#include "sim/collision.h"
#include "sim/permutation.h"
#include "sim/random.h"
#include "sim/space_filling_curve.h"
#include "sim/state_text.h"

namespace powderflow::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kWallPartner = -2;     // fail(): the partner was a wall
constexpr int kUnknownPartner = -1;  // fail(): no partner (NaN, energy)

// Keeps a periodic coordinate in [lo, lo + length), as selects (the drift loop
// vectorises): above: c - length; below: c + length, or lo when -tiny + length
// rounds to the upper end. lo = -inf, length = +inf (an open axis): c.
inline double wrapped(double c, double lo, double length) {
  const double hi = lo + length;
  const double up = c + length;
  const double below = up >= hi ? lo : up;
  return c >= hi ? c - length : (c < lo ? below : c);
}

// Minimum image as selects (vectorisable twin of sim::minimum_image); length = +inf: d.
inline double nearest_image(double d, double length) {
  const double half = 0.5 * length;
  return d > half ? d - length : (d < -half ? d + length : d);
}

std::string format_number(double v) {
  std::ostringstream out;
  out.precision(3);
  out << v;
  return out.str();
}

// The calibrated damping cannot reach the pair's restitution at this dt: a
// stability error with the step that keeps it within 1 % (timestep.h).
StabilityError unreachable_restitution(const TimestepReport &report, double dt, const std::string &what,
                                       const std::string &pair) {
  double suggested = report.restitution_dt;
  for (const auto &pt : report.pairs) {
    if (pt.pair == pair) suggested = pt.contact_time / pt.steps_needed;
  }
  std::ostringstream msg;
  msg << what << " (pair type " << pair << "). The time step " << format_number(dt)
      << " tau is too large for " << pair << " contacts: suggested stable time step "
      << format_number(suggested) << " tau (Hertz contact time / steps needed for its restitution).";
  return StabilityError(msg.str(), -1, pair, suggested);
}

}  // namespace

Engine::Engine(const io::Scene &scene, const io::Frame &initial) : Engine(scene, initial, true) {}

Engine::Engine(const io::Scene &scene, const io::Frame &initial, bool compute_initial_forces)
    : scene_(scene),
      box_(initial.box),
      dt_(scene.time_step),
      steady_(scene.steady_window, scene.steady_tolerance, scene.steady_blocks) {
  if (!(dt_ > 0.0)) throw std::invalid_argument("run.time_step must be > 0");
  if (scene.check_every < 1) throw std::invalid_argument("run.check_every must be >= 1");
  if (!(scene.max_overlap > 0.0)) throw std::invalid_argument("run.max_overlap must be > 0");
  const double theta = scene.inclination_deg * std::numbers::pi / 180.0;
  gravity_ = scene.gravity * Vec3(std::sin(theta), 0.0, -std::cos(theta));
  backing_wall_ = scene.bed_backing_wall;
  recycle_ = scene.bed_drain == io::DrainFate::kRecycle;

  const io::ParticleArrays &a = initial.particles;
  const std::size_t n = a.size();
  // Without a bed there is nothing to fall out of: no drain plane.
  const std::optional<double> bed_bottom = io::bed_bottom(a);
  drain_z_ = bed_bottom ? *bed_bottom - scene.bed_drain_depth : -kInf;
  p_.resize(n);
  std::array<bool, io::kNumSpecies> present{};
  double d_min = kInf;
  for (std::size_t i = 0; i < n; ++i) {
    const int s = a.species[i];
    if (s < 0 || s >= io::kNumSpecies) {
      throw std::invalid_argument("particle " + std::to_string(a.id[i]) + " has unknown species " +
                                  std::to_string(s));
    }
    if (!(a.radius[i] > 0.0) || !(a.mass[i] > 0.0)) {
      throw std::invalid_argument("particle " + std::to_string(a.id[i]) +
                                  " needs a positive radius and mass");
    }
    present[s] = true;
    p_.id[i] = a.id[i];
    p_.species[i] = s;
    p_.radius[i] = a.radius[i];
    p_.inv_radius[i] = 1.0 / a.radius[i];
    p_.mass[i] = a.mass[i];
    // A checkpoint's particles below the drain plane drained before it was
    // taken (step() drains in the step that crosses): the same state again.
    p_.drained[i] = s != io::kBed && a.z[i] < drain_z_;
    drained_ += p_.drained[i];
    const bool fixed = s == io::kBed || p_.drained[i];
    p_.inv_mass[i] = fixed ? 0.0 : 1.0 / a.mass[i];
    p_.inv_inertia[i] = fixed ? 0.0 : 1.0 / (0.4 * a.mass[i] * a.radius[i] * a.radius[i]);
    p_.x[i] = a.x[i];
    p_.y[i] = a.y[i];
    p_.z[i] = a.z[i];
    p_.vx[i] = fixed ? 0.0 : a.vx[i];
    p_.vy[i] = fixed ? 0.0 : a.vy[i];
    p_.vz[i] = fixed ? 0.0 : a.vz[i];
    p_.wx[i] = fixed ? 0.0 : a.wx[i];
    p_.wy[i] = fixed ? 0.0 : a.wy[i];
    p_.wz[i] = fixed ? 0.0 : a.wz[i];
    if (s != io::kBed) d_min = std::min(d_min, 2.0 * a.radius[i]);
    for (int ax = 0; ax < 3; ++ax) {
      const double c = ax == 0 ? a.x[i] : (ax == 1 ? a.y[i] : a.z[i]);
      if (box_.periodic[ax] && !(c >= box_.lo[ax] && c < box_.hi[ax])) {
        throw std::invalid_argument("particle " + std::to_string(a.id[i]) +
                                    " lies outside the periodic box along " + std::string(1, "xyz"[ax]));
      }
    }
  }
  d_min_ = std::isfinite(d_min) ? d_min : 2.0 * p_.radius.front();
  skin_ = kSkinFraction * d_min_;
  // The minimum image bounds the list's cut-off 2 r_max + skin by half the
  // shortest periodic length: in a small box the skin shrinks to fit (the
  // trajectory does not depend on it), down to kMinSkinFraction; below that
  // the list reports the box as too small.
  double half_box = kInf;
  for (int ax = 0; ax < 3; ++ax) {
    if (box_.periodic[ax]) half_box = std::min(half_box, 0.5 * box_.length(ax));
  }
  const double room = half_box - 2.0 * *std::max_element(p_.radius.begin(), p_.radius.end());
  if (skin_ >= room) skin_ = std::max(kMinSkinFraction * d_min_, 0.9 * room);
  storage_of_.resize(n);
  for (std::size_t i = 0; i < n; ++i) storage_of_[i] = static_cast<std::uint32_t>(i);

  // One law per species pair, its normal damping calibrated to this dt on the
  // species' mean particles (sim/collision.h). Pairs absent from the run keep
  // the closed form: calibrating them could fail at a dt meant for others.
  const double fall = 2.0 * scene.gravity * scene.fill_height;
  report_ = estimate_timestep(scene, fall > 1.0 ? std::sqrt(fall) : 1.0);
  for (int s = 0; s < io::kNumSpecies; ++s) {
    for (int t = s; t < io::kNumSpecies; ++t) {
      PairLaw law = make_pair_law(scene, s, t);
      const bool used =
          present[s] && (present[t] || (t == io::kBed && backing_wall_)) && !(s == io::kBed && t == io::kBed);
      if (used) {
        // Restitution is a property of the cohesionless impact: with SJKR a
        // slow impact may stick and never separate.
        PairLaw dry = law;
        dry.cohesion = 0.0;
        const SpeciesParticle ps = mean_particle(scene, s), pt = mean_particle(scene, t);
        try {
          calibrate_damping(dry, ps.radius, pt.radius, ps.mass, pt.mass, dt_);
        } catch (const std::runtime_error &e) {
          throw unreachable_restitution(report_, dt_, e.what(), io::pair_name(s, t));
        }
        law.damping_scale = dry.damping_scale;
      }
      laws_[s][t] = laws_[t][s] = law;
      rolling_ = rolling_ || (used && law.rolling_friction > 0.0);
    }
  }

  for (int s = 0; s < io::kNumSpecies; ++s) {
    side_wall_laws_[s] = laws_[s][io::kBed];
    side_wall_laws_[s].cohesion = 0.0;
  }
  wall_shear_.assign_zero(n);
  side_shear_lo_.assign_zero(n);
  side_shear_hi_.assign_zero(n);
  if (compute_initial_forces) {
    rebuild();
    rebuild_pending_ = false;
    compute_forces(false);
    ke_start_ = kinetic_energy();
  }
}

Engine Engine::from_checkpoint(const io::Scene &scene, const io::Checkpoint &checkpoint) {
  Engine e(scene, checkpoint.frame, false);
  e.restore_state(checkpoint.engine_state);
  e.list_ = build_neighbor_list(e.p_, e.box_, e.skin_);
  e.shear_ = distribute_history(checkpoint.history, e.list_, e.p_.id);
  e.wall_shear_ = distribute_wall_history(kBackingWallId, checkpoint.history, e.p_.id);
  e.trigger_.reset(e.p_);
  e.rebuild_pending_ = false;
  if (e.time() != checkpoint.frame.time) {
    // Another time step than the checkpoint's: keep its clock. (The energy
    // budget's interval since the last check is weighted at the new step
    // once; its bound is twice the budget, far looser than that.)
    e.time_origin_ = checkpoint.frame.time;
    e.step_origin_ = e.step_;
  }
  return e;
}

std::int64_t Engine::step_at(double t) const {
  return step_origin_ + std::max<std::int64_t>(0, std::llround((t - time_origin_) / dt_));
}

void Engine::set_side_walls(bool on) {
  side_walls_ = on;
  side_shear_lo_.assign_zero(p_.size());
  side_shear_hi_.assign_zero(p_.size());
}

void Engine::start_flow() {
  set_side_walls(false);
  flowing_ = true;
  step_ = 0;
  time_origin_ = 0.0;
  step_origin_ = 0;
  ke_start_ = kinetic_energy();
  gravity_work_ = 0.0;
  last_power_ = 0.0;
  last_check_step_ = 0;
  for (const std::size_t i : storage_of_) {
    last_power_ +=
        p_.mass[i] *
        (p_.fixed(i) ? 0.0 : gravity_.x() * p_.vx[i] + gravity_.y() * p_.vy[i] + gravity_.z() * p_.vz[i]);
  }
  steady_ = SteadyStateDetector(scene_.steady_window, scene_.steady_tolerance, scene_.steady_blocks);
  steady_just_detected_ = steady_.add(0.0, ke_start_);
}

void Engine::rebuild() {
  const io::ContactHistory history = collect_history(list_, p_.id, shear_);
  // The old list, its springs and force slots are dead from here; freed before
  // the new list is built they do not add to the peak memory (at N_r = 300
  // flowing, 79 -> 67 MB; docs/performance.md). compute_forces re-sizes the slots.
  list_ = NeighborList{};
  shear_ = PairShear{};
  for (auto *v : {&pfx_, &pfy_, &pfz_, &pcx_, &pcy_, &pcz_}) std::vector<double>().swap(*v);
  std::vector<std::uint8_t>().swap(touching_);
  if (reorder_ && (step_ < sorted_at_step_ || step_ - sorted_at_step_ >= resort_every_)) {
    // Along a Morton curve of the current positions, on cells of the smallest
    // mobile diameter: a lubricant particle's partners lie a few cells away.
    permute_storage(morton_order(p_.x, p_.y, p_.z, d_min_));
    sorted_at_step_ = step_;
  } else if (!reorder_ && !std::is_sorted(p_.rank.begin(), p_.rank.end())) {
    permute_storage(std::vector<std::uint32_t>(storage_of_));
  }
  list_ = build_neighbor_list(p_, box_, skin_);
  shear_ = distribute_history(history, list_, p_.id);
  trigger_.reset(p_);
  ++rebuilds_;
}

void Engine::drain_fallen() {
  std::vector<std::size_t> fallen;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    if (!p_.fixed(i) && p_.z[i] < drain_z_) fallen.push_back(i);
  }
  if (recycle_) {
    recycle(std::move(fallen));
    rebuild_pending_ = true;
    return;
  }
  for (const std::size_t i : fallen) {
    p_.drained[i] = 1;
    p_.inv_mass[i] = p_.inv_inertia[i] = 0.0;
    for (auto *v :
         {&p_.vx, &p_.vy, &p_.vz, &p_.wx, &p_.wy, &p_.wz, &p_.fx, &p_.fy, &p_.fz, &p_.tx, &p_.ty, &p_.tz})
      (*v)[i] = 0.0;
    ++drained_;
  }
  // Before this step's forces: the old list still pairs the drained particles.
  rebuild_pending_ = true;
}

// Each fallen particle re-enters at rest, its centre two radii above the
// flow's top: the highest top of a particle touching another (bed included),
// so that a particle in flight does not count. (Counting everything, each
// re-entry went above the last one, still falling: the rough bed's N_r = 300
// built a column up to z = 262 in its filling and kept re-entering from there,
// session 36.) The (x, y) is hashed from (seed, id, step): a restart needs no
// generator state, and taking them in rank order keeps every bit independent
// of the storage order. Where the spot overlaps anything (one placed before it
// in the same step, a particle in flight), it goes just above all it overlaps,
// until it overlaps nothing. While the filling's side walls stand, x is drawn
// between them, clear of both.
void Engine::recycle(std::vector<std::size_t> fallen) {
  std::sort(fallen.begin(), fallen.end(),
            [&](std::size_t a, std::size_t b) { return p_.rank[a] < p_.rank[b]; });
  const double lx = box_.length(0), ly = box_.length(1), lz = box_.length(2);
  const auto in_chute = [&](std::size_t k) { return !(p_.z[k] < drain_z_) && !p_.drained[k]; };
  const auto gap2 = [&](std::size_t i, std::size_t k) {  // squared distance minus squared contact distance
    const double dx = minimum_image(p_.x[i] - p_.x[k], lx, box_.periodic[0]);
    const double dy = minimum_image(p_.y[i] - p_.y[k], ly, box_.periodic[1]);
    const double dz = minimum_image(p_.z[i] - p_.z[k], lz, box_.periodic[2]);
    const double reach = p_.radius[i] + p_.radius[k];
    return dx * dx + dy * dy + dz * dz - reach * reach;
  };
  // The list holds every pair within reach of the last build's positions plus the skin; a pair that
  // closed by more since then is missed, which only lowers the top that step (positions alone decide).
  double top = -kInf, top_of_all = -kInf;
  for (std::size_t q = 0; q < list_.num_pairs(); ++q) {
    const std::size_t i = list_.first[q], j = list_.second[q];
    if (!in_chute(i) || !in_chute(j) || !(gap2(i, j) < 0.0)) continue;
    top = std::max({top, p_.z[i] + p_.radius[i], p_.z[j] + p_.radius[j]});
  }
  for (std::size_t i = 0; i < p_.size(); ++i) {
    if (in_chute(i)) top_of_all = std::max(top_of_all, p_.z[i] + p_.radius[i]);
  }
  if (top == -kInf) top = top_of_all;  // nothing touches: above everything, as before
  for (const std::size_t i : fallen) {
    Random rng =
        Random::keyed(scene_.seed, static_cast<std::uint64_t>(p_.id[i]), static_cast<std::uint64_t>(step_));
    const double r = p_.radius[i];
    p_.x[i] = side_walls_ ? box_.lo[0] + r + rng.uniform() * (box_.length(0) - 2.0 * r)
                          : wrapped(box_.lo[0] + rng.uniform() * box_.length(0), box_.lo[0], box_.length(0));
    p_.y[i] = wrapped(box_.lo[1] + rng.uniform() * box_.length(1), box_.lo[1], box_.length(1));
    p_.z[i] = top + 2.0 * r;
    // Each pass lifts it above the tops of all it overlaps (a maximum: no order dependence).
    for (bool lifted = true; lifted;) {
      double above = -kInf;
      for (std::size_t k = 0; k < p_.size(); ++k) {
        if (k == i || !in_chute(k) || !(gap2(i, k) < 0.0)) continue;  // those placed before it included
        above = std::max(above, p_.z[k] + p_.radius[k] + r);
      }
      lifted = above > p_.z[i];
      if (lifted) p_.z[i] = above;
    }
    for (auto *v : {&p_.vx, &p_.vy, &p_.vz, &p_.wx, &p_.wy, &p_.wz}) (*v)[i] = 0.0;
    for (PairShear *s : {&wall_shear_, &side_shear_lo_, &side_shear_hi_}) {
      if (s->sx.empty()) continue;
      s->sx[i] = s->sy[i] = s->sz[i] = 0.0;
    }
    ++recycled_;
  }
}

void Engine::set_storage_reordering(bool on, std::int64_t every) {
  reorder_ = on;
  resort_every_ = std::max<std::int64_t>(1, every);
  if (!on) rebuild_pending_ = true;
}

void Engine::permute_storage(const std::vector<std::uint32_t> &order) {
  apply_order(p_.id, order);
  apply_order(p_.species, order);
  apply_order(p_.rank, order);
  apply_order(p_.drained, order);
  for (auto *v : {&p_.radius, &p_.inv_radius, &p_.mass, &p_.inv_mass, &p_.inv_inertia, &p_.x,  &p_.y,
                  &p_.z,      &p_.vx,         &p_.vy,   &p_.vz,       &p_.wx,          &p_.wy, &p_.wz,
                  &p_.fx,     &p_.fy,         &p_.fz,   &p_.tx,       &p_.ty,          &p_.tz}) {
    apply_order(*v, order);
  }
  for (PairShear *s : {&wall_shear_, &side_shear_lo_, &side_shear_hi_}) {
    for (auto *v : {&s->sx, &s->sy, &s->sz}) apply_order(*v, order);
  }
  for (std::size_t i = 0; i < p_.size(); ++i) storage_of_[p_.rank[i]] = static_cast<std::uint32_t>(i);
}

void Engine::step() {
  const auto n = static_cast<std::ptrdiff_t>(p_.size());
  const double h = 0.5 * dt_, dt = dt_;
  // An open axis as lo = -inf, length = +inf: wrapped() and nearest_image()
  // then return their argument unchanged, so the loop needs no per-axis
  // branch (with one, GCC unswitches it and the version that runs is scalar).
  const double lox = box_.periodic[0] ? box_.lo[0] : -kInf, lx = box_.periodic[0] ? box_.length(0) : kInf;
  const double loy = box_.periodic[1] ? box_.lo[1] : -kInf, ly = box_.periodic[1] ? box_.length(1) : kInf;
  const double loz = box_.periodic[2] ? box_.lo[2] : -kInf, lz = box_.periodic[2] ? box_.length(2) : kInf;
  // Fixed particles have 1/m = 1/I = 0, v = F = 0: the same arithmetic leaves
  // them exactly where they are, so the loop has no branch and vectorises.
  const double *__restrict im = p_.inv_mass.data();
  const double *__restrict ii = p_.inv_inertia.data();
  const double *__restrict fx = p_.fx.data(), *__restrict fy = p_.fy.data(), *__restrict fz = p_.fz.data();
  const double *__restrict tx = p_.tx.data(), *__restrict ty = p_.ty.data(), *__restrict tz = p_.tz.data();
  double *__restrict x = p_.x.data(), *__restrict y = p_.y.data(), *__restrict z = p_.z.data();
  double *__restrict vx = p_.vx.data(), *__restrict vy = p_.vy.data(), *__restrict vz = p_.vz.data();
  double *__restrict wx = p_.wx.data(), *__restrict wy = p_.wy.data(), *__restrict wz = p_.wz.data();
  const double *__restrict x0 = trigger_.x0(), *__restrict y0 = trigger_.y0(), *__restrict z0 = trigger_.z0();
  // Half kick, drift and the rebuild test in one pass (one fork/join fewer).
  // `if (parallel: ...)`: a bare `if` would also turn off the simd part below
  // the threshold (OpenMP 5), and small scenes would run the scalar loop.
  // The rebuild test is frame-free (sim/neighbor_list.h, DisplacementBox).
  double dx_lo = kInf, dy_lo = kInf, dz_lo = kInf, dx_hi = -kInf, dy_hi = -kInf, dz_hi = -kInf;
  double lowest_mobile = kInf;
  // clang-format off
#pragma omp parallel for simd schedule(static) reduction(min : dx_lo, dy_lo, dz_lo, lowest_mobile) \
    reduction(max : dx_hi, dy_hi, dz_hi) if (parallel : n >= kParallelMinimum)
  // clang-format on
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    const double a = h * im[i], b = h * ii[i];
    vx[i] += a * fx[i];
    vy[i] += a * fy[i];
    vz[i] += a * fz[i];
    wx[i] += b * tx[i];
    wy[i] += b * ty[i];
    wz[i] += b * tz[i];
    const double cx = wrapped(x[i] + dt * vx[i], lox, lx);
    const double cy = wrapped(y[i] + dt * vy[i], loy, ly);
    const double cz = wrapped(z[i] + dt * vz[i], loz, lz);
    x[i] = cx;
    y[i] = cy;
    z[i] = cz;
    const double dx = nearest_image(cx - x0[i], lx), dy = nearest_image(cy - y0[i], ly),
                 dz = nearest_image(cz - z0[i], lz);
    dx_lo = std::min(dx_lo, dx);
    dy_lo = std::min(dy_lo, dy);
    dz_lo = std::min(dz_lo, dz);
    dx_hi = std::max(dx_hi, dx);
    dy_hi = std::max(dy_hi, dy);
    dz_hi = std::max(dz_hi, dz);
    lowest_mobile = std::min(lowest_mobile, im[i] > 0.0 ? cz : kInf);
  }
  if (lowest_mobile < drain_z_) drain_fallen();
  const DisplacementBox moved{{dx_lo, dy_lo, dz_lo}, {dx_hi, dy_hi, dz_hi}};
  if (rebuild_pending_ || moved.rebuild_due(skin_)) {
    rebuild();
    rebuild_pending_ = false;
  }
  compute_forces(true);
  ++step_;
  steady_just_detected_ = false;
  if (step_ % scene_.check_every == 0) check_state();
}

namespace {

// The touching pairs of one block of the pair list, copied into contiguous
// arrays (lanes) so that the contact law runs over them as one SIMD loop;
// listed pairs not touching never reach it. 64 pairs: 14 KB, stays in L1
// (measured: 256, 55 KB, writes past L1 and is 10-30 % slower; 32 and 128 no faster).
constexpr std::ptrdiff_t kPairBlock = 64;
struct ContactLanes {
  alignas(64) double dx[kPairBlock], dy[kPairBlock], dz[kPairBlock], r2[kPairBlock];
  alignas(64) double r_i[kPairBlock], r_j[kPairBlock], inv_r[kPairBlock], inv_m[kPairBlock];
  alignas(64) double inv_r_min[kPairBlock];
  alignas(64) double vx[kPairBlock], vy[kPairBlock], vz[kPairBlock];  // v_i - v_j
  alignas(64) double wx[kPairBlock], wy[kPairBlock], wz[kPairBlock];  // r_i w_i + r_j w_j
  alignas(64) double sx[kPairBlock], sy[kPairBlock], sz[kPairBlock];  // shear history, in and out
  alignas(64) double fx[kPairBlock], fy[kPairBlock], fz[kPairBlock];  // force on first
  alignas(64) double cx[kPairBlock], cy[kPairBlock], cz[kPairBlock];  // n x F_t
  alignas(64) double rx[kPairBlock], ry[kPairBlock], rz[kPairBlock];  // w_i - w_j in, rolling torque on i out
  alignas(64) std::uint32_t pair[kPairBlock], law[kPairBlock];
};

}  // namespace

// Called by every thread of compute_forces' parallel region (or serially):
// the loop is an orphaned `omp for`; `worst` is the calling thread's own.
// Per block of the list: (1) the distance test, zeros for pairs apart, and
// the touching pairs packed into lanes; (2) the contact law over the lanes
// (SIMD); (3) results back to the pairs' slots. A pair's arithmetic does not
// depend on its block, its lane or the thread: trajectories stay independent
// of the thread count and of the storage order.
template <io::NormalModel kNormal, io::TangentialModel kTangential, bool kRolling>
void Engine::pair_pass(double &worst) {
  const auto num_pairs = static_cast<std::ptrdiff_t>(list_.num_pairs());
  const double lx = box_.length(0), ly = box_.length(1), lz = box_.length(2);
  const bool px = box_.periodic[0], py = box_.periodic[1], pz = box_.periodic[2];
  const bool cut_x = side_walls_;
  const double lx_image = px ? lx : kInf, ly_image = py ? ly : kInf, lz_image = pz ? lz : kInf;
  // Raw pointers: the stores below (the uint8 flags in particular) would
  // otherwise make the compiler reload every vector's data pointer per pair.
  const std::uint32_t *__restrict first = list_.first.data(), *__restrict second = list_.second.data();
  const double *__restrict x = p_.x.data(), *__restrict y = p_.y.data(), *__restrict z = p_.z.data();
  const double *__restrict vx = p_.vx.data(), *__restrict vy = p_.vy.data(), *__restrict vz = p_.vz.data();
  const double *__restrict wx = p_.wx.data(), *__restrict wy = p_.wy.data(), *__restrict wz = p_.wz.data();
  const double *__restrict rad = p_.radius.data(), *__restrict inv_rad = p_.inv_radius.data();
  const double *__restrict inv_m = p_.inv_mass.data();
  const std::int32_t *__restrict species = p_.species.data();
  double *__restrict sx = shear_.sx.data(), *__restrict sy = shear_.sy.data(),
                     *__restrict sz = shear_.sz.data();
  double *__restrict ffx = pfx_.data(), *__restrict ffy = pfy_.data(), *__restrict ffz = pfz_.data();
  double *__restrict fcx = pcx_.data(), *__restrict fcy = pcy_.data(), *__restrict fcz = pcz_.data();
  double *__restrict frx = prx_.data(), *__restrict fry = pry_.data(), *__restrict frz = prz_.data();
  std::uint8_t *__restrict touching = touching_.data();
  const PairLaw *__restrict laws = &laws_[0][0];
  const double dt = dt_;
  ContactLanes lanes;
  const std::ptrdiff_t num_blocks = (num_pairs + kPairBlock - 1) / kPairBlock;
#pragma omp for schedule(static)
  for (std::ptrdiff_t b = 0; b < num_blocks; ++b) {
    const std::ptrdiff_t q_end = std::min(num_pairs, (b + 1) * kPairBlock);
    int m = 0;
    for (std::ptrdiff_t q = b * kPairBlock; q < q_end; ++q) {
      const std::uint32_t i = first[q], j = second[q];
      const double dx_raw = x[i] - x[j];
      const double dx = nearest_image(dx_raw, lx_image), dy = nearest_image(y[i] - y[j], ly_image),
                   dz = nearest_image(z[i] - z[j], lz_image);
      const double ri = rad[i], rj = rad[j], rs = ri + rj;
      const double r2 = dx * dx + dy * dy + dz * dz;
      // During filling the side walls cut the x period: no pair across it.
      if (r2 >= rs * rs || (cut_x && std::abs(dx_raw) > 0.5 * lx)) {
        // Zero force slots: the gather adds every listed pair without a branch.
        // (Measured: storing every pair to a lane and advancing only on contact,
        // branch-free, is 15-20 % slower than this branch.) A pair that stays
        // apart already holds zeros: only a pair that was touching (or a new
        // list's slot, marked touching by compute_forces) is cleared.
        if (touching[q]) {
          touching[q] = 0;
          sx[q] = sy[q] = sz[q] = 0.0;
          ffx[q] = ffy[q] = ffz[q] = fcx[q] = fcy[q] = fcz[q] = 0.0;
          if constexpr (kRolling) frx[q] = fry[q] = frz[q] = 0.0;
        }
        continue;
      }
      lanes.dx[m] = dx;
      lanes.dy[m] = dy;
      lanes.dz[m] = dz;
      lanes.r2[m] = r2;
      lanes.r_i[m] = ri;
      lanes.r_j[m] = rj;
      // R* and m* from the stored inverses: the same values as 1/(1/r_i + 1/r_j)
      // and 1/(1/m_i + 1/m_j) (1/m = 0 for a fixed partner), two divisions fewer.
      lanes.inv_r[m] = inv_rad[i] + inv_rad[j];
      lanes.inv_r_min[m] = std::max(inv_rad[i], inv_rad[j]);  // 1 / min(r_i, r_j)
      lanes.inv_m[m] = inv_m[i] + inv_m[j];
      lanes.vx[m] = vx[i] - vx[j];
      lanes.vy[m] = vy[i] - vy[j];
      lanes.vz[m] = vz[i] - vz[j];
      lanes.wx[m] = ri * wx[i] + rj * wx[j];
      lanes.wy[m] = ri * wy[i] + rj * wy[j];
      lanes.wz[m] = ri * wz[i] + rj * wz[j];
      if constexpr (kRolling) {
        lanes.rx[m] = wx[i] - wx[j];
        lanes.ry[m] = wy[i] - wy[j];
        lanes.rz[m] = wz[i] - wz[j];
      }
      lanes.sx[m] = sx[q];
      lanes.sy[m] = sy[q];
      lanes.sz[m] = sz[q];
      lanes.law[m] = static_cast<std::uint32_t>(species[i] * io::kNumSpecies + species[j]);
      lanes.pair[m] = static_cast<std::uint32_t>(q);
      ++m;
    }
    double block_worst = 0.0;
#pragma omp simd reduction(max : block_worst)
    for (int k = 0; k < m; ++k) {
      const double dist = std::sqrt(lanes.r2[k]);
      const double inv_dist = 1.0 / dist;
      const double r_i = lanes.r_i[k], r_j = lanes.r_j[k], overlap = r_i + r_j - dist;
      const double nx = lanes.dx[k] * inv_dist, ny = lanes.dy[k] * inv_dist, nz = lanes.dz[k] * inv_dist;
      // v_rel = (v_i - v_j) - (r_i w_i + r_j w_j) x n
      const double spin_x = lanes.wx[k], spin_y = lanes.wy[k], spin_z = lanes.wz[k];
      const double v_x = lanes.vx[k] - (spin_y * nz - spin_z * ny);
      const double v_y = lanes.vy[k] - (spin_z * nx - spin_x * nz);
      const double v_z = lanes.vz[k] - (spin_x * ny - spin_y * nx);
      double ftx, fty, ftz, f_elastic;
      const PairLaw &law = laws[lanes.law[k]];
      const double r_eff = 1.0 / lanes.inv_r[k];
      contact_forces<kNormal, kTangential>(law, overlap, r_i, r_j, r_eff, 1.0 / lanes.inv_m[k], nx, ny, nz,
                                           v_x, v_y, v_z, lanes.sx[k], lanes.sy[k], lanes.sz[k], dt,
                                           lanes.fx[k], lanes.fy[k], lanes.fz[k], ftx, fty, ftz, f_elastic);
      if constexpr (kRolling) {
        contact::rolling_cdt(law.rolling_friction, f_elastic, r_eff, nx, ny, nz, lanes.rx[k], lanes.ry[k],
                             lanes.rz[k], lanes.rx[k], lanes.ry[k], lanes.rz[k]);
      }
      lanes.cx[k] = ny * ftz - nz * fty;  // n x F_t
      lanes.cy[k] = nz * ftx - nx * ftz;
      lanes.cz[k] = nx * fty - ny * ftx;
      block_worst = std::max(block_worst, overlap * lanes.inv_r_min[k]);
    }
    for (int k = 0; k < m; ++k) {
      const std::uint32_t q = lanes.pair[k];
      sx[q] = lanes.sx[k];
      sy[q] = lanes.sy[k];
      sz[q] = lanes.sz[k];
      ffx[q] = lanes.fx[k];
      ffy[q] = lanes.fy[k];
      ffz[q] = lanes.fz[k];
      fcx[q] = lanes.cx[k];
      fcy[q] = lanes.cy[k];
      fcz[q] = lanes.cz[k];
      if constexpr (kRolling) {
        frx[q] = lanes.rx[k];
        fry[q] = lanes.ry[k];
        frz[q] = lanes.rz[k];
      }
      touching[q] = 1;
    }
    worst = std::max(worst, block_worst);
  }
}

void Engine::wall_contact(const PairLaw &law, std::size_t i, int axis, double sign, double gap,
                          PairShear &shear, std::size_t slot, double &fx, double &fy, double &fz, double &tx,
                          double &ty, double &tz, double &worst) const {
  const double r = p_.radius[i];
  if (gap >= r) {
    shear.sx[slot] = shear.sy[slot] = shear.sz[slot] = 0.0;
    return;
  }
  ContactInput in;
  in.overlap = r - gap;
  in.distance = gap;
  in.r_i = r;
  in.r_j = kInf;
  in.m_i = p_.mass[i];
  in.m_j = kInf;
  in.n = Vec3::Zero();
  in.n[axis] = sign;
  in.w_rel = Vec3(p_.wx[i], p_.wy[i], p_.wz[i]);
  in.v_rel = Vec3(p_.vx[i], p_.vy[i], p_.vz[i]) - (r * in.w_rel).cross(in.n);
  Vec3 xi(shear.sx[slot], shear.sy[slot], shear.sz[slot]);
  const ContactOutput out = evaluate_contact(law, in, xi, dt_);
  shear.sx[slot] = xi.x();
  shear.sy[slot] = xi.y();
  shear.sz[slot] = xi.z();
  const Vec3 c = in.n.cross(out.f_tangential);
  fx += out.force.x();
  fy += out.force.y();
  fz += out.force.z();
  tx -= r * c.x();
  ty -= r * c.y();
  tz -= r * c.z();
  if (law.rolling_friction > 0.0) {
    tx += out.torque_rolling.x();
    ty += out.torque_rolling.y();
    tz += out.torque_rolling.z();
  }
  worst = std::max(worst, in.overlap / r);
}

void Engine::compute_forces(bool second_half_kick) {
  using io::NormalModel;
  using io::TangentialModel;
  const PairLaw &any = laws_[0][0];  // the models are scene-wide: dispatch once per pass
  const std::size_t np = list_.num_pairs();
  // No-ops while the list stands: the arrays are reallocated only at rebuilds.
  // A new list (rebuild() frees touching_) starts with every pair marked
  // touching, so the pair pass writes each slot once, carried springs and stale
  // rolling slots included.
  if (touching_.size() != np) touching_.assign(np, 1);
  for (auto *v : {&pfx_, &pfy_, &pfz_, &pcx_, &pcy_, &pcz_}) v->resize(np);
  if (rolling_) {
    for (auto *v : {&prx_, &pry_, &prz_}) v->resize(np);
  }
  // Gather (below): each particle sums its pairs in ascending pair order, so
  // the result does not depend on the number of threads. Pairs not touching
  // hold zeros, and x + 0 = x: the sum does not depend on which of them the
  // list holds.
  const auto n = static_cast<std::ptrdiff_t>(p_.size());
  const double lx = box_.length(0), lox = box_.lo[0];
  const double gx = gravity_.x(), gy = gravity_.y(), gz = gravity_.z();
  const double h = 0.5 * dt_;
  const std::uint32_t *__restrict inc_off = list_.incident_offsets.data(), *__restrict inc =
                                                                               list_.incident.data();
  const double *__restrict ffx = pfx_.data(), *__restrict ffy = pfy_.data(), *__restrict ffz = pfz_.data();
  const double *__restrict fcx = pcx_.data(), *__restrict fcy = pcy_.data(), *__restrict fcz = pcz_.data();
  const double *__restrict frx = prx_.data(), *__restrict fry = pry_.data(), *__restrict frz = prz_.data();
  const bool rolling = rolling_;
  const double *__restrict mass = p_.mass.data(), *__restrict rad = p_.radius.data();
  const double *__restrict inv_m = p_.inv_mass.data(), *__restrict inv_i = p_.inv_inertia.data();
  const double *__restrict px = p_.x.data(), *__restrict pz = p_.z.data();
  double *__restrict out_fx = p_.fx.data(), *__restrict out_fy = p_.fy.data(),
                     *__restrict out_fz = p_.fz.data();
  double *__restrict out_tx = p_.tx.data(), *__restrict out_ty = p_.ty.data(),
                     *__restrict out_tz = p_.tz.data();
  double *__restrict vx = p_.vx.data(), *__restrict vy = p_.vy.data(), *__restrict vz = p_.vz.data();
  double *__restrict wx = p_.wx.data(), *__restrict wy = p_.wy.data(), *__restrict wz = p_.wz.data();
  double *__restrict wsx = wall_shear_.sx.data(), *__restrict wsy = wall_shear_.sy.data(),
                     *__restrict wsz = wall_shear_.sz.data();
  const bool backing = backing_wall_, sides = side_walls_;
  static constexpr double kSigns[2] = {1.0, -1.0};  // first of its pair, second
  double worst = 0.0;
  // One parallel region for the pair pass and the gather (one fork/join per
  // force evaluation); the implicit barrier of the pair loop separates them.
#pragma omp parallel reduction(max : worst) if (n >= kParallelMinimum)
  {
    if (any.normal == NormalModel::kHertz) {
      if (any.tangential == TangentialModel::kLiggghts) {
        pair_pass_rolling_or_not<NormalModel::kHertz, TangentialModel::kLiggghts>(worst);
      } else {
        pair_pass_rolling_or_not<NormalModel::kHertz, TangentialModel::kLammps>(worst);
      }
    } else if (any.tangential == TangentialModel::kLiggghts) {
      pair_pass_rolling_or_not<NormalModel::kHertzStiffness, TangentialModel::kLiggghts>(worst);
    } else {
      pair_pass_rolling_or_not<NormalModel::kHertzStiffness, TangentialModel::kLammps>(worst);
    }
    // A contiguous run of particles per thread holding an equal share of the
    // work (incident pairs, plus one per particle for its own cost): the
    // static split's locality without its imbalance. No sum depends on it.
    const auto share = [&](int t) {
      if (t == 0) return std::ptrdiff_t{0};
      const auto T = static_cast<std::uint64_t>(omp_get_num_threads());
      if (static_cast<std::uint64_t>(t) == T) return n;
      const std::uint64_t goal =
          (inc_off[n] + static_cast<std::uint64_t>(n)) * static_cast<std::uint64_t>(t) / T;
      std::ptrdiff_t lo = 0, hi = n;  // first k with inc_off[k] + k >= goal
      while (lo < hi) {
        const std::ptrdiff_t mid = lo + (hi - lo) / 2;
        if (inc_off[mid] + static_cast<std::uint64_t>(mid) < goal)
          lo = mid + 1;
        else
          hi = mid;
      }
      return lo;
    };
    const std::ptrdiff_t k_end = share(omp_get_thread_num() + 1);
    for (std::ptrdiff_t k = share(omp_get_thread_num()); k < k_end; ++k) {
      if (inv_m[k] == 0.0) {
        out_fx[k] = out_fy[k] = out_fz[k] = out_tx[k] = out_ty[k] = out_tz[k] = 0.0;
        continue;
      }
      const double m = mass[k], r = rad[k];
      double fx = m * gx, fy = m * gy, fz = m * gz;
      double tx = 0.0, ty = 0.0, tz = 0.0;
      for (std::uint32_t e = inc_off[k]; e < inc_off[k + 1]; ++e) {
        const std::uint32_t code = inc[e], q = code >> 1;
        // x + (-1 y) is x - y exactly. A load, not a select: GCC makes the
        // select a branch, which mispredicts where a particle's partners turn
        // from lower to higher rank.
        const double sign = kSigns[code & 1u];
        fx += sign * ffx[q];
        fy += sign * ffy[q];
        fz += sign * ffz[q];
        tx -= r * fcx[q];
        ty -= r * fcy[q];
        tz -= r * fcz[q];
        if (rolling) {
          tx += sign * frx[q];
          ty += sign * fry[q];
          tz += sign * frz[q];
        }
      }
      const auto i = static_cast<std::size_t>(k);
      if (backing) {
        if (pz[k] < r) {
          wall_contact(laws_[p_.species[i]][io::kBed], i, 2, 1.0, pz[k], wall_shear_, i, fx, fy, fz, tx, ty,
                       tz, worst);
        } else {
          wsx[k] = wsy[k] = wsz[k] = 0.0;
        }
      }
      if (sides) {
        wall_contact(side_wall_laws_[p_.species[i]], i, 0, 1.0, px[k] - lox, side_shear_lo_, i, fx, fy, fz,
                     tx, ty, tz, worst);
        wall_contact(side_wall_laws_[p_.species[i]], i, 0, -1.0, lox + lx - px[k], side_shear_hi_, i, fx, fy,
                     fz, tx, ty, tz, worst);
      }
      out_fx[k] = fx;
      out_fy[k] = fy;
      out_fz[k] = fz;
      out_tx[k] = tx;
      out_ty[k] = ty;
      out_tz[k] = tz;
      if (second_half_kick) {  // here, not in a loop of its own: one fork/join fewer
        const double a = h * inv_m[k], b = h * inv_i[k];
        vx[k] += a * fx;
        vy[k] += a * fy;
        vz[k] += a * fz;
        wx[k] += b * tx;
        wy[k] += b * ty;
        wz[k] += b * tz;
      }
    }
  }
  deepest_overlap_ = worst;
  if (worst > scene_.max_overlap) check_overlap(worst);
}

void Engine::check_overlap(double worst) const {
  // Rare path: find the offending contact by geometry alone.
  const double lx = box_.length(0), ly = box_.length(1), lz = box_.length(2);
  std::size_t culprit = 0;
  int partner = kWallPartner;
  double found = -1.0;
  std::int64_t other_id = -1;
  for (std::size_t q = 0; q < list_.num_pairs(); ++q) {
    if (!touching_[q]) continue;
    const std::uint32_t i = list_.first[q], j = list_.second[q];
    const double dx = minimum_image(p_.x[i] - p_.x[j], lx, box_.periodic[0]);
    const double dy = minimum_image(p_.y[i] - p_.y[j], ly, box_.periodic[1]);
    const double dz = minimum_image(p_.z[i] - p_.z[j], lz, box_.periodic[2]);
    const double overlap = p_.radius[i] + p_.radius[j] - std::sqrt(dx * dx + dy * dy + dz * dz);
    const double ratio = overlap / std::min(p_.radius[i], p_.radius[j]);
    if (ratio > found) {
      found = ratio;
      // Name the mobile (or the smaller) particle of the pair.
      const bool pick_j = p_.fixed(i) || (!p_.fixed(j) && p_.radius[j] < p_.radius[i]);
      culprit = pick_j ? j : i;
      partner = p_.species[pick_j ? i : j];
      other_id = p_.id[pick_j ? i : j];
    }
  }
  for (std::size_t i = 0; i < p_.size(); ++i) {
    if (p_.fixed(i)) continue;
    double gap = kInf;
    if (backing_wall_) gap = p_.z[i];
    if (side_walls_) {
      gap = std::min({gap, p_.x[i] - box_.lo[0], box_.lo[0] + lx - p_.x[i]});
    }
    const double ratio = (p_.radius[i] - gap) / p_.radius[i];
    if (ratio > found) {
      found = ratio;
      culprit = i;
      partner = kWallPartner;
      other_id = -1;
    }
  }
  std::ostringstream what;
  what << "overlap of " << format_number(std::max(found, worst)) << " x the smaller radius";
  if (other_id >= 0)
    what << " with particle " << other_id;
  else
    what << " with a wall";
  what << " exceeds run.max_overlap = " << scene_.max_overlap;
  // Seen at N_r = 300 (docs/results/nr300-carried): a fast flow squeezes
  // lubricant between a bulk sphere and the bed far beyond a binary impact's
  // overlap, and 4e-5, 2e-5 and 1e-5 all stopped within 0.4 tau of each other.
  fail(
      what.str(), culprit, partner,
      " If a smaller step stops at the same moment, the overlap is the physics, not the step (e.g. a small "
      "particle squeezed between heavier ones in a fast flow): then raise run.max_overlap; the energy budget "
      "still stops a real blow-up.");
}

void Engine::check_state() {
  const std::size_t n = p_.size();
  double ke = 0.0, power = 0.0, fastest = -1.0;
  std::size_t fastest_i = 0;
  for (const std::size_t i : storage_of_) {  // rank order: sums independent of storage
    if (p_.fixed(i)) continue;
    const double vals[] = {p_.x[i],  p_.y[i],  p_.z[i],  p_.vx[i], p_.vy[i], p_.vz[i],
                           p_.wx[i], p_.wy[i], p_.wz[i], p_.fx[i], p_.fy[i], p_.fz[i]};
    for (double v : vals) {
      if (!std::isfinite(v)) fail("non-finite position, velocity or force", i, kUnknownPartner);
    }
    const double v2 = p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i];
    const double w2 = p_.wx[i] * p_.wx[i] + p_.wy[i] * p_.wy[i] + p_.wz[i] * p_.wz[i];
    const double e = 0.5 * p_.mass[i] * v2 + 0.5 * w2 / p_.inv_inertia[i];
    ke += e;
    power += p_.mass[i] * (gravity_.x() * p_.vx[i] + gravity_.y() * p_.vy[i] + gravity_.z() * p_.vz[i]);
    if (e / p_.mass[i] > fastest) {
      fastest = e / p_.mass[i];
      fastest_i = i;
    }
    for (int ax = 0; ax < 3; ++ax) {
      const double c = ax == 0 ? p_.x[i] : (ax == 1 ? p_.y[i] : p_.z[i]);
      if (box_.periodic[ax] && !(c >= box_.lo[ax] && c < box_.hi[ax])) {
        fail(std::string("particle left the periodic box along ") + "xyz"[ax], i, kUnknownPartner);
      }
    }
  }
  // Energy budget (trapezoidal work of gravity between checks). Collisions
  // dissipate, cohesion releases little: a blow-up exceeds it by far.
  gravity_work_ += 0.5 * (last_power_ + power) * static_cast<double>(step_ - last_check_step_) * dt_;
  last_power_ = power;
  last_check_step_ = step_;
  const double bound =
      2.0 * (ke_start_ + std::max(gravity_work_, 0.0)) + 1e-3 * scene_.gravity * static_cast<double>(n);
  if (ke > bound) {
    fail("kinetic energy " + format_number(ke) + " exceeds the energy budget " + format_number(bound) +
             " (start + work of gravity)",
         fastest_i, kUnknownPartner);
  }
  if (flowing_) steady_just_detected_ = steady_.add(time(), ke);
}

void Engine::fail(const std::string &what, std::size_t i, int partner_species,
                  const std::string &after) const {
  const int s = p_.species[i];
  // The pair type to blame: the given one, else the stiffest (shortest
  // contact) pair the particle's species takes part in.
  std::string pair;
  double contact_time = kInf;
  const std::string own = io::kSpeciesNames[s];
  for (const auto &pt : report_.pairs) {
    const auto dash = pt.pair.find('-');
    const bool involves = pt.pair.substr(0, dash) == own || pt.pair.substr(dash + 1) == own;
    if (partner_species >= 0) {
      if (pt.pair != io::pair_name(std::min(s, partner_species), std::max(s, partner_species))) {
        continue;
      }
    } else if (partner_species == kWallPartner) {
      if (pt.pair != own + "-wall") continue;
    } else if (!involves) {
      continue;
    }
    if (pt.contact_time < contact_time) {
      contact_time = pt.contact_time;
      pair = pt.pair;
    }
  }
  if (pair.empty()) {
    pair = partner_species >= 0 ? io::pair_name(std::min(s, partner_species), std::max(s, partner_species))
                                : own;
    contact_time = report_.min_contact_time;
  }
  const double suggested = contact_time / kStepsPerContact;
  std::ostringstream msg;
  msg << "numerical instability at step " << step_ << " (t = " << time() << " tau"
      << (flowing_ ? "" : " of filling") << "): " << what << " (particle id " << p_.id[i] << ", "
      << io::kSpeciesNames[s] << "; pair type " << pair << "). ";
  if (dt_ > suggested) {
    msg << "The time step " << format_number(dt_) << " tau is too large for " << pair
        << " contacts: suggested stable time step " << format_number(suggested)
        << " tau (Hertz contact time / " << kStepsPerContact << ")." << after;
    throw StabilityError(msg.str(), p_.id[i], pair, suggested);
  }
  // The step already resolves the contact: the forces themselves are out of
  // balance (e.g. cohesion far above what the Hertz stiffness can hold).
  const double smaller = dt_ / 10;
  msg << "The time step " << format_number(dt_) << " tau is already below the stable estimate "
      << format_number(suggested) << " tau for " << pair
      << " contacts, so the overlap is driven by the forces, not the step: check the cohesion against the "
         "stiffness (docs/physics.md, SJKR equilibrium overlap). If the contacts are faster than the "
         "estimate, "
         "try a suggested stable time step "
      << format_number(smaller) << " tau." << after;
  throw StabilityError(msg.str(), p_.id[i], pair, smaller);
}

std::size_t Engine::num_contacts() const {
  std::size_t n = 0;
  for (auto t : touching_) n += t;
  return n;
}

double Engine::kinetic_energy() const {
  double ke = 0.0;
  for (const std::size_t i : storage_of_) {
    if (p_.fixed(i)) continue;
    const double v2 = p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i];
    const double w2 = p_.wx[i] * p_.wx[i] + p_.wy[i] * p_.wy[i] + p_.wz[i] * p_.wz[i];
    ke += 0.5 * p_.mass[i] * v2 + 0.5 * w2 / p_.inv_inertia[i];
  }
  return ke;
}

io::Frame Engine::frame() const {
  io::Frame f;
  f.step = step_;
  f.time = time();
  f.box = box_;
  f.has_angular_velocity = true;
  io::ParticleArrays &a = f.particles;
  auto in_rank_order = [this](const auto &v) {
    std::remove_cvref_t<decltype(v)> out(v.size());
    for (std::size_t k = 0; k < v.size(); ++k) out[k] = v[storage_of_[k]];
    return out;
  };
  a.id = in_rank_order(p_.id);
  a.species = in_rank_order(p_.species);
  for (const auto &[out, in] : {std::pair{&a.radius, &p_.radius},
                                {&a.mass, &p_.mass},
                                {&a.x, &p_.x},
                                {&a.y, &p_.y},
                                {&a.z, &p_.z},
                                {&a.vx, &p_.vx},
                                {&a.vy, &p_.vy},
                                {&a.vz, &p_.vz},
                                {&a.wx, &p_.wx},
                                {&a.wy, &p_.wy},
                                {&a.wz, &p_.wz}}) {
    *out = in_rank_order(*in);
  }
  return f;
}

io::Checkpoint Engine::checkpoint() const {
  if (side_walls_) throw std::logic_error("checkpoints are written during the flow only");
  io::Checkpoint cp;
  cp.frame = frame();
  cp.history = collect_history(list_, p_.id, shear_);
  collect_wall_history(kBackingWallId, p_.id, wall_shear_, cp.history);
  sort_by_ids(cp.history);
  cp.engine_state = state_text();
  return cp;
}

std::string Engine::state_text() const {
  std::ostringstream out;
  out << "powderflow-engine-state 3\n";
  out << "step " << step_ << "\n";
  out << "flowing " << (flowing_ ? 1 : 0) << "\n";
  out << "ke_start " << hex_double(ke_start_) << "\n";
  out << "gravity_work " << hex_double(gravity_work_) << "\n";
  out << "last_power " << hex_double(last_power_) << "\n";
  out << "last_check_step " << last_check_step_ << "\n";
  out << "clock_origin " << hex_double(time_origin_) << " " << step_origin_ << "\n";
  out << "recycled " << recycled_ << "\n";
  // Forces of the last evaluation used the half-step velocity and advanced
  // the shear history: they cannot be recomputed from the frame.
  out << "forces " << p_.size() << "\n";
  for (const std::size_t i : storage_of_) {  // the frame's order
    out << hex_double(p_.fx[i]) << " " << hex_double(p_.fy[i]) << " " << hex_double(p_.fz[i]) << " "
        << hex_double(p_.tx[i]) << " " << hex_double(p_.ty[i]) << " " << hex_double(p_.tz[i]) << "\n";
  }
  out << steady_.serialize();
  return out.str();
}

void Engine::restore_state(const std::string &text) {
  std::istringstream in(text);
  auto expect = [&](const char *key) {
    std::string k;
    if (!(in >> k) || k != key) {
      throw std::runtime_error(std::string("checkpoint: engine state lacks '") + key + "'");
    }
  };
  auto read_hex = [&](const char *key) {
    expect(key);
    std::string v;
    in >> v;
    return parse_hex_double(v);
  };
  std::string tag;
  int version = 0;
  if (!(in >> tag >> version) || tag != "powderflow-engine-state" || version < 1 || version > 3) {
    throw std::runtime_error("checkpoint: not a version-1, -2 or -3 powderflow engine state");
  }
  expect("step");
  in >> step_;
  int flowing = 0;
  expect("flowing");
  in >> flowing;
  flowing_ = flowing != 0;
  ke_start_ = read_hex("ke_start");
  gravity_work_ = read_hex("gravity_work");
  last_power_ = read_hex("last_power");
  expect("last_check_step");
  in >> last_check_step_;
  if (version >= 2) {  // version 1 (before time-step changes at restarts): origin zero
    time_origin_ = read_hex("clock_origin");
    in >> step_origin_;
  }
  if (version >= 3) {  // earlier versions could not recycle
    expect("recycled");
    in >> recycled_;
  }
  std::size_t n = 0;
  expect("forces");
  in >> n;
  if (n != p_.size()) {
    throw std::runtime_error("checkpoint: engine state has forces for " + std::to_string(n) +
                             " particles, the frame has " + std::to_string(p_.size()));
  }
  for (std::size_t i = 0; i < n; ++i) {
    std::string v[6];
    for (auto &s : v) in >> s;
    if (!in) throw std::runtime_error("checkpoint: engine state forces are truncated");
    p_.fx[i] = parse_hex_double(v[0]);
    p_.fy[i] = parse_hex_double(v[1]);
    p_.fz[i] = parse_hex_double(v[2]);
    p_.tx[i] = parse_hex_double(v[3]);
    p_.ty[i] = parse_hex_double(v[4]);
    p_.tz[i] = parse_hex_double(v[5]);
  }
  std::string rest((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  steady_.deserialize(rest);
}

}  // namespace powderflow::sim
