// The scene: a complete, validated description of one simulation, read from an
// INI file. Every key, its unit and its default is documented in
// docs/scene-format.md; units are d_p, m_p, g, tau (see frame.h).
#pragma once

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/frame.h"

namespace powderflow::io {

enum class NormalModel { kHertz, kHertzStiffness };
enum class TangentialModel { kLiggghts, kLammps };
enum class CohesionModel { kSjkr, kSjkr2 };
enum class SizeDistribution { kUniform, kGaussian };
enum class HeavinessReading { kDensity, kMass };
enum class Precision { kFloat64, kFloat32 };
enum class LubricantPlacement { kAttached, kRandom };
// What becomes of a mobile particle that falls out of the chute (bed.drain).
enum class DrainFate { kLeave, kRecycle };

struct PairMaterial {
  double friction = 0.0;     // Coulomb coefficient, >= 0
  double restitution = 1.0;  // normal coefficient, (0, 1]
  double cohesion = 0.0;     // SJKR cohesion energy density, m_p g / d_p^2
  double rolling_friction = 0.0;  // CDT rolling-friction coefficient mu_r, >= 0 (0 = none)
};

// A gaussian diameter distribution is cut at this many standard deviations.
inline constexpr double kGaussianCutSigmas = 3.0;

struct SpeciesSpec {
  double diameter = 1.0;        // mean diameter, d_p
  double polydispersity = 0.0;  // relative half-width (uniform) or std (gaussian)
  SizeDistribution distribution = SizeDistribution::kUniform;
  double density = 0.0;         // m_p / d_p^3, derived for the lubricant
  std::int64_t count = 0;

  // How far a diameter may lie from the mean, relative to it: p (uniform) or 3 p (gaussian).
  double spread() const {
    return distribution == SizeDistribution::kGaussian ? kGaussianCutSigmas * polydispersity : polydispersity;
  }
  double smallest_diameter() const { return diameter * (1.0 - spread()); }
  double largest_diameter() const { return diameter * (1.0 + spread()); }
};

struct Scene {
  std::string source;          // file the scene came from (for messages)
  std::string text;            // the file's text, verbatim
  std::vector<std::string> overrides;  // "key=value" applied on top

  std::string name = "scene";
  std::uint64_t seed = 1;

  // box: periodic in x and y, open in z; gravity tilted by the inclination
  double length_x = 5.0, length_y = 5.0;
  double inclination_deg = 24.0;
  double gravity = 1.0;

  SpeciesSpec bulk, lubricant;
  double number_ratio = 0.0;  // lubricant particles per bulk particle
  double heaviness = 2.4;     // bulk-to-lubricant ratio of density or mass
  HeavinessReading heaviness_of = HeavinessReading::kDensity;

  double bed_diameter = 1.0;
  double bed_spacing = 1.0;  // simple cubic lattice pitch, d_p
  bool bed_backing_wall = true;
  double bed_drain_depth = 1.0;  // d_p below the bed's bottom where mobile particles leave the run
  DrainFate bed_drain = DrainFate::kLeave;

  // [contact]
  NormalModel normal_model = NormalModel::kHertz;
  TangentialModel tangential_model = TangentialModel::kLiggghts;
  CohesionModel cohesion_model = CohesionModel::kSjkr;
  double youngs_modulus = 9.25e6;  // m_p g / d_p^2, one value for every species
  double poisson_ratio = 0.3;
  double reference_velocity = 1.0;  // sqrt(g d_p), hertz-stiffness damping fit
  bool tangential_reduce = false;
  // pair[a][b] for species codes kBulk, kLubricant, kBed; symmetric.
  std::array<std::array<PairMaterial, kNumSpecies>, kNumSpecies> pair{};

  // [fill]
  double fill_height = 7.0;   // d_p above the bed
  double settle_time = 2.0;   // tau with side walls before flow starts
  LubricantPlacement lubricant_placement = LubricantPlacement::kAttached;

  // [run]
  double time_step = 1e-5;        // tau
  double duration = 10.0;         // tau of flow after the walls are removed
  double output_interval = 0.1;   // tau between frames
  std::int64_t flush_every = 1;   // frames between HDF5 flushes
  Precision precision = Precision::kFloat64;
  int compression = 1;            // deflate level, 0 = off
  double steady_window = 5.0;     // tau
  double steady_tolerance = 0.01; // relative KE band
  double after_steady = 0.0;       // tau of flow after the steady state began; 0: run the whole duration
  int steady_blocks = 5;          // 1: every KE sample in the band; B: the means of B equal spans
  std::int64_t check_every = 100; // steps between stability checks
  double max_overlap = 0.2;       // fraction of the smaller radius

  const PairMaterial& material(int a, int b) const { return pair[a][b]; }
};

// Error in a scene: names the file, the key and (when known) the line.
class SceneError : public std::runtime_error {
 public:
  SceneError(const std::string& file, const std::string& key, int line, const std::string& what);
  const std::string& file() const { return file_; }
  const std::string& key() const { return key_; }
  int line() const { return line_; }

 private:
  std::string file_, key_;
  int line_;
};

// Parse and validate. overrides are "section.key=value" and win over the file.
Scene parse_scene(const std::string& text, const std::string& source,
                  const std::vector<std::string>& overrides = {});
Scene read_scene(const std::string& path, const std::vector<std::string>& overrides = {});

// The scene with every key resolved, as INI text that parse_scene reads back to
// an equal Scene. Stored in trajectories so a run describes how it was made.
std::string to_ini(const Scene& scene);

// One row per key: for docs and for tests that check the docs are complete.
struct SceneKey {
  std::string key, unit, default_value, allowed, description;
};
const std::vector<SceneKey>& scene_keys();
// The key's row of docs/scene-format.md's table ("| `key` | unit | default | allowed | meaning |\n").
std::string markdown_row(const SceneKey& key);

std::string pair_name(int a, int b);  // "bulk-lubricant", ...

// Some pair has rolling friction (the engine, the deck and the memory estimate then carry it).
bool has_rolling_friction(const Scene& scene);

}  // namespace powderflow::io
