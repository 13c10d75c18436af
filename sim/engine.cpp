#include "sim/engine.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <numbers>
#include <sstream>

#include "sim/collision.h"
#include "sim/state_text.h"

namespace powderflow::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kWallPartner = -2;     // fail(): the partner was a wall
constexpr int kUnknownPartner = -1;  // fail(): no partner (NaN, energy)

// Keeps a periodic coordinate in [lo, lo + length).
inline void wrap(double& c, double lo, double length) {
  if (c >= lo + length) {
    c -= length;
  } else if (c < lo) {
    c += length;
    if (c >= lo + length) c = lo;  // -tiny + length rounds to length
  }
}

std::string format_number(double v) {
  std::ostringstream out;
  out.precision(3);
  out << v;
  return out.str();
}

}  // namespace

Engine::Engine(const io::Scene& scene, const io::Frame& initial) : Engine(scene, initial, true) {}

Engine::Engine(const io::Scene& scene, const io::Frame& initial, bool compute_initial_forces)
    : scene_(scene),
      box_(initial.box),
      dt_(scene.time_step),
      steady_(scene.steady_window, scene.steady_tolerance) {
  if (!(dt_ > 0.0)) throw std::invalid_argument("run.time_step must be > 0");
  if (scene.check_every < 1) throw std::invalid_argument("run.check_every must be >= 1");
  if (!(scene.max_overlap > 0.0)) throw std::invalid_argument("run.max_overlap must be > 0");
  const double theta = scene.inclination_deg * std::numbers::pi / 180.0;
  gravity_ = scene.gravity * Vec3(std::sin(theta), 0.0, -std::cos(theta));
  backing_wall_ = scene.bed_backing_wall;

  const io::ParticleArrays& a = initial.particles;
  const std::size_t n = a.size();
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
    p_.mass[i] = a.mass[i];
    const bool fixed = s == io::kBed;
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
    if (!fixed) d_min = std::min(d_min, 2.0 * a.radius[i]);
    for (int ax = 0; ax < 3; ++ax) {
      const double c = ax == 0 ? a.x[i] : (ax == 1 ? a.y[i] : a.z[i]);
      if (box_.periodic[ax] && !(c >= box_.lo[ax] && c < box_.hi[ax])) {
        throw std::invalid_argument("particle " + std::to_string(a.id[i]) +
                                    " lies outside the periodic box along " + std::string(1, "xyz"[ax]));
      }
    }
  }
  skin_ = kSkinFraction * (std::isfinite(d_min) ? d_min : 2.0 * p_.radius.front());

  // One law per species pair, its normal damping calibrated to this dt on the
  // species' mean particles (sim/collision.h). Pairs absent from the run keep
  // the closed form: calibrating them could fail at a dt meant for others.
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
        calibrate_damping(dry, ps.radius, pt.radius, ps.mass, pt.mass, dt_);
        law.damping_scale = dry.damping_scale;
      }
      laws_[s][t] = laws_[t][s] = law;
    }
  }
  const double fall = 2.0 * scene.gravity * scene.fill_height;
  report_ = estimate_timestep(scene, fall > 1.0 ? std::sqrt(fall) : 1.0);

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

Engine Engine::from_checkpoint(const io::Scene& scene, const io::Checkpoint& checkpoint) {
  Engine e(scene, checkpoint.frame, false);
  e.restore_state(checkpoint.engine_state);
  e.list_ = build_neighbor_list(e.p_, e.box_, e.skin_);
  e.shear_ = distribute_history(checkpoint.history, e.list_, e.p_.id);
  e.wall_shear_ = distribute_wall_history(kBackingWallId, checkpoint.history, e.p_.id);
  e.trigger_.reset(e.p_);
  e.rebuild_pending_ = false;
  return e;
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
  ke_start_ = kinetic_energy();
  gravity_work_ = 0.0;
  last_power_ = 0.0;
  last_check_step_ = 0;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    last_power_ +=
        p_.mass[i] *
        (p_.fixed(i) ? 0.0 : gravity_.x() * p_.vx[i] + gravity_.y() * p_.vy[i] + gravity_.z() * p_.vz[i]);
  }
  steady_ = SteadyStateDetector(scene_.steady_window, scene_.steady_tolerance);
  steady_just_detected_ = steady_.add(0.0, ke_start_);
}

void Engine::rebuild() {
  const io::ContactHistory history = collect_history(list_, p_.id, shear_);
  list_ = build_neighbor_list(p_, box_, skin_);
  shear_ = distribute_history(history, list_, p_.id);
  trigger_.reset(p_);
  ++rebuilds_;
}

void Engine::step() {
  const auto n = static_cast<std::ptrdiff_t>(p_.size());
  const double h = 0.5 * dt_;
  const bool px = box_.periodic[0], py = box_.periodic[1], pz = box_.periodic[2];
  // Half kick, drift and the rebuild test in one pass (one fork/join fewer).
  int moved_beyond_skin = 0;
#pragma omp parallel for schedule(static) reduction(max : moved_beyond_skin) if (n >= kParallelMinimum)
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    if (p_.inv_mass[i] == 0.0) continue;
    const double im = h * p_.inv_mass[i], ii = h * p_.inv_inertia[i];
    p_.vx[i] += im * p_.fx[i];
    p_.vy[i] += im * p_.fy[i];
    p_.vz[i] += im * p_.fz[i];
    p_.wx[i] += ii * p_.tx[i];
    p_.wy[i] += ii * p_.ty[i];
    p_.wz[i] += ii * p_.tz[i];
    p_.x[i] += dt_ * p_.vx[i];
    p_.y[i] += dt_ * p_.vy[i];
    p_.z[i] += dt_ * p_.vz[i];
    if (px) wrap(p_.x[i], box_.lo[0], box_.length(0));
    if (py) wrap(p_.y[i], box_.lo[1], box_.length(1));
    if (pz) wrap(p_.z[i], box_.lo[2], box_.length(2));
    if (trigger_.moved_beyond(static_cast<std::size_t>(i), p_, box_, skin_)) moved_beyond_skin = 1;
  }
  if (rebuild_pending_ || moved_beyond_skin) {
    rebuild();
    rebuild_pending_ = false;
  }
  compute_forces(true);
  ++step_;
  steady_just_detected_ = false;
  if (step_ % scene_.check_every == 0) check_state();
}

template <io::NormalModel kNormal, io::TangentialModel kTangential>
double Engine::pair_pass() {
  const auto num_pairs = static_cast<std::ptrdiff_t>(list_.num_pairs());
  touching_.resize(list_.num_pairs());
  for (auto* v : {&pfx_, &pfy_, &pfz_, &pcx_, &pcy_, &pcz_}) v->resize(list_.num_pairs());
  const double lx = box_.length(0), ly = box_.length(1), lz = box_.length(2);
  const bool px = box_.periodic[0], py = box_.periodic[1], pz = box_.periodic[2];
  const bool cut_x = side_walls_;
  double worst = 0.0;
#pragma omp parallel for schedule(static) reduction(max : worst) if (num_pairs >= kParallelMinimum)
  for (std::ptrdiff_t q = 0; q < num_pairs; ++q) {
    const std::uint32_t i = list_.first[q], j = list_.second[q];
    double dx = p_.x[i] - p_.x[j];
    const double rs = p_.radius[i] + p_.radius[j];
    bool contact = !(cut_x && std::abs(dx) > 0.5 * lx);
    double dy = 0.0, dz = 0.0, r2 = 0.0;
    if (contact) {
      dx = minimum_image(dx, lx, px);
      dy = minimum_image(p_.y[i] - p_.y[j], ly, py);
      dz = minimum_image(p_.z[i] - p_.z[j], lz, pz);
      r2 = dx * dx + dy * dy + dz * dz;
      contact = r2 < rs * rs;
    }
    if (!contact) {
      touching_[q] = 0;
      shear_.sx[q] = shear_.sy[q] = shear_.sz[q] = 0.0;
      continue;
    }
    const double dist = std::sqrt(r2);
    ContactInput in;
    in.overlap = rs - dist;
    in.distance = dist;
    in.r_i = p_.radius[i];
    in.r_j = p_.radius[j];
    in.m_i = p_.inv_mass[i] == 0.0 ? kInf : p_.mass[i];
    in.m_j = p_.inv_mass[j] == 0.0 ? kInf : p_.mass[j];
    in.n = Vec3(dx, dy, dz) / dist;
    const Vec3 spin =
        in.r_i * Vec3(p_.wx[i], p_.wy[i], p_.wz[i]) + in.r_j * Vec3(p_.wx[j], p_.wy[j], p_.wz[j]);
    in.v_rel = Vec3(p_.vx[i] - p_.vx[j], p_.vy[i] - p_.vy[j], p_.vz[i] - p_.vz[j]) - spin.cross(in.n);
    Vec3 xi(shear_.sx[q], shear_.sy[q], shear_.sz[q]);
    const ContactOutput out =
        evaluate_contact_as<kNormal, kTangential>(laws_[p_.species[i]][p_.species[j]], in, xi, dt_);
    shear_.sx[q] = xi.x();
    shear_.sy[q] = xi.y();
    shear_.sz[q] = xi.z();
    const Vec3 c = in.n.cross(out.f_tangential);
    pfx_[q] = out.force.x();
    pfy_[q] = out.force.y();
    pfz_[q] = out.force.z();
    pcx_[q] = c.x();
    pcy_[q] = c.y();
    pcz_[q] = c.z();
    touching_[q] = 1;
    worst = std::max(worst, in.overlap / std::min(in.r_i, in.r_j));
  }
  return worst;
}

void Engine::wall_contact(std::size_t i, int axis, double sign, double gap, PairShear& shear,
                          std::size_t slot, double& fx, double& fy, double& fz, double& tx, double& ty,
                          double& tz, double& worst) const {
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
  in.v_rel = Vec3(p_.vx[i], p_.vy[i], p_.vz[i]) - (r * Vec3(p_.wx[i], p_.wy[i], p_.wz[i])).cross(in.n);
  Vec3 xi(shear.sx[slot], shear.sy[slot], shear.sz[slot]);
  const ContactOutput out = evaluate_contact(laws_[p_.species[i]][io::kBed], in, xi, dt_);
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
  worst = std::max(worst, in.overlap / r);
}

void Engine::compute_forces(bool second_half_kick) {
  using io::NormalModel;
  using io::TangentialModel;
  const PairLaw& any = laws_[0][0];  // the models are scene-wide: dispatch once per pass
  double worst = 0.0;
  if (any.normal == NormalModel::kHertz) {
    worst = any.tangential == TangentialModel::kLiggghts
                ? pair_pass<NormalModel::kHertz, TangentialModel::kLiggghts>()
                : pair_pass<NormalModel::kHertz, TangentialModel::kLammps>();
  } else {
    worst = any.tangential == TangentialModel::kLiggghts
                ? pair_pass<NormalModel::kHertzStiffness, TangentialModel::kLiggghts>()
                : pair_pass<NormalModel::kHertzStiffness, TangentialModel::kLammps>();
  }

  // Gather: each particle sums its pairs in ascending pair order, so the
  // result does not depend on the number of threads.
  const auto n = static_cast<std::ptrdiff_t>(p_.size());
  const double lx = box_.length(0);
#pragma omp parallel for schedule(static) reduction(max : worst) if (n >= kParallelMinimum)
  for (std::ptrdiff_t k = 0; k < n; ++k) {
    if (p_.inv_mass[k] == 0.0) {
      p_.fx[k] = p_.fy[k] = p_.fz[k] = p_.tx[k] = p_.ty[k] = p_.tz[k] = 0.0;
      continue;
    }
    const double m = p_.mass[k], r = p_.radius[k];
    double fx = m * gravity_.x(), fy = m * gravity_.y(), fz = m * gravity_.z();
    double tx = 0.0, ty = 0.0, tz = 0.0;
    for (std::uint32_t e = list_.incident_offsets[k]; e < list_.incident_offsets[k + 1]; ++e) {
      const std::uint32_t code = list_.incident[e], q = code >> 1;
      if (!touching_[q]) continue;
      if (code & 1u) {
        fx -= pfx_[q];
        fy -= pfy_[q];
        fz -= pfz_[q];
      } else {
        fx += pfx_[q];
        fy += pfy_[q];
        fz += pfz_[q];
      }
      tx -= r * pcx_[q];
      ty -= r * pcy_[q];
      tz -= r * pcz_[q];
    }
    const auto i = static_cast<std::size_t>(k);
    if (backing_wall_) {
      wall_contact(i, 2, 1.0, p_.z[k], wall_shear_, i, fx, fy, fz, tx, ty, tz, worst);
    }
    if (side_walls_) {
      wall_contact(i, 0, 1.0, p_.x[k] - box_.lo[0], side_shear_lo_, i, fx, fy, fz, tx, ty, tz, worst);
      wall_contact(i, 0, -1.0, box_.lo[0] + lx - p_.x[k], side_shear_hi_, i, fx, fy, fz, tx, ty, tz, worst);
    }
    p_.fx[k] = fx;
    p_.fy[k] = fy;
    p_.fz[k] = fz;
    p_.tx[k] = tx;
    p_.ty[k] = ty;
    p_.tz[k] = tz;
    if (second_half_kick) {  // here, not in a loop of its own: one fork/join fewer
      const double im = 0.5 * dt_ * p_.inv_mass[k], ii = 0.5 * dt_ * p_.inv_inertia[k];
      p_.vx[k] += im * fx;
      p_.vy[k] += im * fy;
      p_.vz[k] += im * fz;
      p_.wx[k] += ii * tx;
      p_.wy[k] += ii * ty;
      p_.wz[k] += ii * tz;
    }
  }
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
  fail(what.str(), culprit, partner);
}

void Engine::check_state() {
  const std::size_t n = p_.size();
  double ke = 0.0, power = 0.0, fastest = -1.0;
  std::size_t fastest_i = 0;
  for (std::size_t i = 0; i < n; ++i) {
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

void Engine::fail(const std::string& what, std::size_t i, int partner_species) const {
  const int s = p_.species[i];
  // The pair type to blame: the given one, else the stiffest (shortest
  // contact) pair the particle's species takes part in.
  std::string pair;
  double contact_time = kInf;
  const std::string own = io::kSpeciesNames[s];
  for (const auto& pt : report_.pairs) {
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
      << io::kSpeciesNames[s] << "; pair type " << pair << "). The time step " << format_number(dt_)
      << " tau is too large for " << pair << " contacts: suggested stable time step "
      << format_number(suggested) << " tau (Hertz contact time / " << kStepsPerContact << ").";
  throw StabilityError(msg.str(), p_.id[i], pair, suggested);
}

double Engine::kinetic_energy() const {
  double ke = 0.0;
  for (std::size_t i = 0; i < p_.size(); ++i) {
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
  io::ParticleArrays& a = f.particles;
  a.id = p_.id;
  a.species = p_.species;
  a.radius = p_.radius;
  a.mass = p_.mass;
  a.x = p_.x;
  a.y = p_.y;
  a.z = p_.z;
  a.vx = p_.vx;
  a.vy = p_.vy;
  a.vz = p_.vz;
  a.wx = p_.wx;
  a.wy = p_.wy;
  a.wz = p_.wz;
  return f;
}

io::Checkpoint Engine::checkpoint() const {
  if (side_walls_) throw std::logic_error("checkpoints are written during the flow only");
  io::Checkpoint cp;
  cp.frame = frame();
  cp.history = collect_history(list_, p_.id, shear_);
  collect_wall_history(kBackingWallId, p_.id, wall_shear_, cp.history);
  cp.engine_state = state_text();
  return cp;
}

std::string Engine::state_text() const {
  std::ostringstream out;
  out << "powderflow-engine-state 1\n";
  out << "step " << step_ << "\n";
  out << "flowing " << (flowing_ ? 1 : 0) << "\n";
  out << "ke_start " << hex_double(ke_start_) << "\n";
  out << "gravity_work " << hex_double(gravity_work_) << "\n";
  out << "last_power " << hex_double(last_power_) << "\n";
  out << "last_check_step " << last_check_step_ << "\n";
  // Forces of the last evaluation used the half-step velocity and advanced
  // the shear history: they cannot be recomputed from the frame.
  out << "forces " << p_.size() << "\n";
  for (std::size_t i = 0; i < p_.size(); ++i) {
    out << hex_double(p_.fx[i]) << " " << hex_double(p_.fy[i]) << " " << hex_double(p_.fz[i]) << " "
        << hex_double(p_.tx[i]) << " " << hex_double(p_.ty[i]) << " " << hex_double(p_.tz[i]) << "\n";
  }
  out << steady_.serialize();
  return out.str();
}

void Engine::restore_state(const std::string& text) {
  std::istringstream in(text);
  auto expect = [&](const char* key) {
    std::string k;
    if (!(in >> k) || k != key) {
      throw std::runtime_error(std::string("checkpoint: engine state lacks '") + key + "'");
    }
  };
  auto read_hex = [&](const char* key) {
    expect(key);
    std::string v;
    in >> v;
    return parse_hex_double(v);
  };
  std::string tag;
  int version = 0;
  if (!(in >> tag >> version) || tag != "powderflow-engine-state" || version != 1) {
    throw std::runtime_error("checkpoint: not a version-1 powderflow engine state");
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
  std::size_t n = 0;
  expect("forces");
  in >> n;
  if (n != p_.size()) {
    throw std::runtime_error("checkpoint: engine state has forces for " + std::to_string(n) +
                             " particles, the frame has " + std::to_string(p_.size()));
  }
  for (std::size_t i = 0; i < n; ++i) {
    std::string v[6];
    for (auto& s : v) in >> s;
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
