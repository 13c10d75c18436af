// Export of a scene and its initial state as a LIGGGHTS 3.8 input deck, so a
// run too large for one machine goes to LIGGGHTS under MPI and comes back to
// the same analysis (its `dump custom` files are read by io/liggghts_dump.h).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "io/frame.h"
#include "io/scene.h"

namespace powderflow::io {

// LIGGGHTS atom IDs start at 1; powderflow ids start at 0.
inline constexpr std::int64_t kLiggghtsIdOffset = 1;

struct LiggghtsDeckOptions {
  std::string data_file = "data.scene";        // written next to the input
  std::string dump_file = "dump.scene";        // LIGGGHTS writes it, relative to its cwd
  std::int64_t run_steps = -1;                 // -1: scene duration / time step
  std::int64_t dump_every = -1;                // -1: scene output interval / time step
  std::int64_t thermo_every = 1000;
  // > 0: the deck continues a trajectory whose state is at this step (`reset_timestep`), so the
  // dumps' steps, and the times read from them (step x timestep), go on from it.
  std::int64_t first_step = 0;
  double skin = -1;                            // -1: 0.4 lubricant diameters
  // Restitution handed to LIGGGHTS per species pair. Defaults to the scene's;
  // the engine passes its calibrated effective values when it calibrates.
  std::array<std::array<double, kNumSpecies>, kNumSpecies> restitution{};
  bool restitution_set = false;
  // bed.drain = recycle on the bare bed (liggghts_recycle_box): the box's height above the floor
  // as a multiple of the frame's (-1: 3), and the steps between re-entries (-1: 0.05 tau).
  double recycle_height_factor = -1;
  std::int64_t recycle_every = -1;
};

// Writes `input_path` (the deck) and options.data_file beside it (same folder).
// Throws std::runtime_error naming the setting LIGGGHTS cannot express, or the
// path that cannot be written. Refuses to overwrite unless overwrite is true.
void write_liggghts_deck(const Scene& scene, const Frame& initial, const std::string& input_path,
                         const LiggghtsDeckOptions& options, bool overwrite);

// The fixed floor of a deck without the backing wall: the bed's bottom minus
// bed.drain_depth, where LIGGGHTS loses what falls out of the chute (boundary
// p p fm) as our engine drains it. nullopt with the backing wall or no bed.
std::optional<double> liggghts_drain_floor(const Scene& scene, const Frame& frame);

// bed.drain = recycle on the bare bed: z is periodic over [floor, ceiling], so
// what falls through the floor comes back at the ceiling, into the re-entry
// slab [slab_bottom, ceiling]; every `every` steps the deck stops each
// particle there and sets it down above the flow (docs/liggghts.md).
struct LiggghtsRecycleBox {
  double floor = 0, ceiling = 0, slab_bottom = 0;
  std::int64_t every = 0;
};
// nullopt unless the scene recycles on a bare bed. Throws std::runtime_error
// naming the setting when the frame does not fit the periodic box.
std::optional<LiggghtsRecycleBox> liggghts_recycle_box(const Scene& scene, const Frame& frame,
                                                       const LiggghtsDeckOptions& options);

// The LIGGGHTS data file (atom_style granular) of a frame: types are species
// codes + 1, with diameters, densities, positions and velocities in full
// precision. With a floor, the box starts there and the particles below it
// (drained before the frame) are left out; with a ceiling, it ends there.
std::string liggghts_data_text(const Frame& frame, std::optional<double> floor = std::nullopt,
                               std::optional<double> ceiling = std::nullopt);

// The input deck alone (no file access).
std::string liggghts_input_text(const Scene& scene, const Frame& initial, const LiggghtsDeckOptions& options);

}  // namespace powderflow::io
