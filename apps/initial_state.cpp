#include "apps/initial_state.h"

#include <cmath>
#include <iostream>

#include "sim/engine.h"
#include "sim/scene_builder.h"

namespace powderflow::apps {

io::Frame settled_initial_state(const io::Scene& scene, bool settle) {
  io::Frame initial = sim::build_chute(scene);
  if (!settle || scene.settle_time <= 0) return initial;
  sim::Engine engine(scene, initial);
  engine.set_side_walls(true);
  const auto settle_steps = std::llround(scene.settle_time / scene.time_step);
  std::cerr << "settling " << settle_steps << " steps inside the side walls\n";
  for (std::int64_t s = 0; s < settle_steps; ++s) engine.step();
  engine.start_flow();
  return engine.frame();
}

}  // namespace powderflow::apps
