// The DEM engine: spheres with translation and rotation in a box periodic in
// x and y (open in z), gravity tilted by the chute angle, a fixed rough bed,
// an optional backing wall, and temporary side walls for filling. One
// velocity-Verlet step per call; the contact law lives behind
// sim/contact_law.h. Design and numerics: docs/physics.md, "Engine".
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

#include "io/frame.h"
#include "io/scene.h"
#include "sim/contact_history.h"
#include "sim/contact_law.h"
#include "sim/neighbor_list.h"
#include "sim/particles.h"
#include "sim/steady_state.h"
#include "sim/timestep.h"

namespace powderflow::sim {

// A numerical instability: NaN/inf, an overlap beyond scene.max_overlap, or
// kinetic energy beyond the energy budget. The message names the particle,
// the pair type and the suggested stable time step.
class StabilityError : public std::runtime_error {
 public:
  StabilityError(const std::string& what, std::int64_t particle_id, std::string pair, double suggested_dt)
      : std::runtime_error(what),
        particle_id_(particle_id),
        pair_(std::move(pair)),
        suggested_dt_(suggested_dt) {}
  std::int64_t particle_id() const { return particle_id_; }
  const std::string& pair() const { return pair_; }
  double suggested_dt() const { return suggested_dt_; }

 private:
  std::int64_t particle_id_;
  std::string pair_;
  double suggested_dt_;
};

// Relative Verlet skin: skin = kSkinFraction * smallest mobile diameter.
// Measured in flowing N_r = 50-300 states (docs/performance.md): 0.45 is 3-16 %
// faster than 0.2 (13-23 % more listed pairs, 2.2-2.3x fewer rebuilds).
inline constexpr double kSkinFraction = 0.45;
// The least a small periodic box may shrink it to (the value before session 13).
inline constexpr double kMinSkinFraction = 0.2;

class Engine {
 public:
  // `initial` holds every particle, the bed (species kBed, fixed) included;
  // its box is the simulation box. Computes the initial forces.
  Engine(const io::Scene& scene, const io::Frame& initial);
  // Continues from a checkpoint written by checkpoint(): the same scene gives
  // the same trajectory as the uninterrupted run, bit for bit. A scene with
  // another run.time_step (a run stopped by the stability error, continued
  // at a smaller step) keeps the checkpoint's clock: from there on
  // time = t_checkpoint + (step - step_checkpoint) * dt, steps still counting up.
  static Engine from_checkpoint(const io::Scene& scene, const io::Checkpoint& checkpoint);

  // One velocity-Verlet step. Throws StabilityError.
  void step();

  // Temporary planes at x = 0 and x = Lx (filling); pairs across the x
  // boundary do not interact while they stand.
  void set_side_walls(bool on);
  bool side_walls() const { return side_walls_; }
  // Starts the flow: removes the side walls, resets step and time to zero,
  // and starts the energy budget and steady-state detection.
  void start_flow();

  // The current state (box, ids, species, radii, masses, x, v, omega).
  io::Frame frame() const;
  // Full state for a restart.
  io::Checkpoint checkpoint() const;
  // Rebuilds the neighbour list before the next force evaluation. Results do
  // not depend on when the list is rebuilt: each particle sums its touching
  // pairs in ascending partner rank, whatever the list holds besides.
  void request_rebuild() { rebuild_pending_ = true; }
  // Storage re-sorting along a Morton curve, at the first rebuild `every`
  // steps after the last sort (on by default). Off puts storage back in the
  // initial frame's order at the next step and keeps it there. Off or on, the
  // trajectory is the same bit for bit; off exists to measure what it buys.
  // Between rebuilds (25-50 steps in a fast flow) particles move a fraction of
  // a lubricant diameter, and a sort costs a third of a rebuild.
  static constexpr std::int64_t kResortEvery = 1000;
  void set_storage_reordering(bool on, std::int64_t every = kResortEvery);

  std::int64_t step_count() const { return step_; }
  double time() const { return time_origin_ + static_cast<double>(step_ - step_origin_) * dt_; }
  // The step at which the clock reaches time t (t >= time()), at this time step.
  std::int64_t step_at(double t) const;
  // The step the clock counts from (0 unless the time step changed at a restart).
  std::int64_t clock_origin_step() const { return step_origin_; }
  double time_step() const { return dt_; }
  double kinetic_energy() const;  // translational + rotational, mobile particles
  // Particles that fell below the drain plane (bed bottom - bed.drain_depth):
  // fixed where they crossed, in no contact; only possible without the backing wall.
  std::size_t num_drained() const { return drained_; }
  // With bed.drain = recycle, how many times a particle crossing the drain
  // plane has re-entered above the flow instead (since the run began; carried
  // by checkpoints).
  std::size_t num_recycled() const { return recycled_; }
  double drain_height() const { return drain_z_; }
  // Storage order (re-sorted at neighbour rebuilds); frame() is in the
  // initial frame's order.
  const Particles& particles() const { return p_; }
  const io::Box& box() const { return box_; }
  const NeighborList& neighbors() const { return list_; }
  std::size_t num_rebuilds() const { return rebuilds_; }
  double skin() const { return skin_; }
  // Pairs of the list touching at the last force evaluation (walls excluded).
  std::size_t num_contacts() const;
  // The deepest particle-particle overlap of the last force evaluation, as a
  // fraction of the pair's smaller radius (what run.max_overlap bounds).
  double deepest_overlap() const { return deepest_overlap_; }
  const TimestepReport& timestep_report() const { return report_; }
  const PairLaw& law(int a, int b) const { return laws_[a][b]; }
  // When steady state began (flow time, tau), once detected.
  std::optional<double> steady_state_time() const { return steady_.start_time(); }
  // True on the step at which steady state was first detected.
  bool steady_state_just_detected() const { return steady_just_detected_; }

 private:
  Engine(const io::Scene& scene, const io::Frame& initial, bool compute_initial_forces);
  void rebuild();
  // storage[k] = storage[order[k]] for every per-particle array; ranks keep
  // the results independent of the storage order.
  void permute_storage(const std::vector<std::uint32_t>& order);
  // Forces and torques; with second_half_kick also v += dt/2 F/m, w += dt/2 T/I.
  void compute_forces(bool second_half_kick);
  // Per-pair forces into the pair arrays; worst overlap ratio into `worst`.
  // kRolling: rolling friction in some pair (a pass without it is unchanged).
  template <io::NormalModel kNormal, io::TangentialModel kTangential, bool kRolling>
  void pair_pass(double& worst);
  template <io::NormalModel kNormal, io::TangentialModel kTangential>
  void pair_pass_rolling_or_not(double& worst) {
    rolling_ ? pair_pass<kNormal, kTangential, true>(worst) : pair_pass<kNormal, kTangential, false>(worst);
  }
  void wall_contact(const PairLaw& law, std::size_t i, int axis, double sign, double gap, PairShear& shear,
                    std::size_t slot, double& fx, double& fy, double& fz, double& tx, double& ty, double& tz,
                    double& worst) const;
  // Drains (or, with bed.drain = recycle, re-inserts) every mobile particle
  // below drain_z_ and schedules a rebuild.
  void drain_fallen();
  void recycle(std::vector<std::size_t> fallen);
  void check_overlap(double worst) const;
  void check_state();
  // `after` closes the message (what else the user may try).
  [[noreturn]] void fail(const std::string& what, std::size_t i, int partner_species,
                         const std::string& after = "") const;
  std::string state_text() const;
  void restore_state(const std::string& text);

  io::Scene scene_;
  io::Box box_;
  Particles p_;
  std::vector<std::uint32_t> storage_of_;  // storage index of the particle of rank k
  std::array<std::array<PairLaw, io::kNumSpecies>, io::kNumSpecies> laws_{};
  // The temporary side walls confine the fill; they are not cohesive (else
  // lubricant stays glued where the walls stood): the bed law without cohesion.
  std::array<PairLaw, io::kNumSpecies> side_wall_laws_{};
  TimestepReport report_;
  double dt_ = 0.0;
  // Clock origin: zero unless the time step changed at a restart.
  double time_origin_ = 0.0;
  std::int64_t step_origin_ = 0;
  Vec3 gravity_ = Vec3::Zero();
  double d_min_ = 0.0;  // smallest mobile diameter
  double skin_ = 0.0;
  bool backing_wall_ = true;
  double drain_z_ = 0.0;
  std::size_t drained_ = 0;
  bool recycle_ = false;
  std::size_t recycled_ = 0;
  bool side_walls_ = false;
  bool flowing_ = false;
  bool rolling_ = false;  // some particle pair has rolling friction

  NeighborList list_;
  RebuildTrigger trigger_;
  bool rebuild_pending_ = true;
  bool reorder_ = true;
  std::int64_t resort_every_ = kResortEvery;
  std::int64_t sorted_at_step_ = -kResortEvery;  // step_ restarts at start_flow()
  std::size_t rebuilds_ = 0;
  double deepest_overlap_ = 0.0;
  PairShear shear_;                      // per pair of list_
  std::vector<std::uint8_t> touching_;   // per pair: in contact at the last evaluation
  std::vector<double> pfx_, pfy_, pfz_;  // per pair: force on first
  std::vector<double> pcx_, pcy_, pcz_;  // per pair: n x F_t (torque = -r n x F_t)
  std::vector<double> prx_, pry_, prz_;  // per pair, with rolling_: rolling torque on first
  PairShear wall_shear_;                 // backing wall, per particle
  PairShear side_shear_lo_, side_shear_hi_;

  std::int64_t step_ = 0;
  // Energy budget: kinetic energy may not exceed twice (KE at the start plus
  // the work done by gravity since), plus a floor.
  double ke_start_ = 0.0, gravity_work_ = 0.0, last_power_ = 0.0;
  std::int64_t last_check_step_ = 0;
  SteadyStateDetector steady_;
  bool steady_just_detected_ = false;
};

}  // namespace powderflow::sim
