// The initial state a LIGGGHTS deck starts from: built from the scene's seed
// and, with settle, settled inside the side walls exactly as `powderflow run`
// does before the flow starts. Shared by export-liggghts and sweep --liggghts.
#pragma once

#include "io/frame.h"
#include "io/scene.h"

namespace powderflow::apps {

io::Frame settled_initial_state(const io::Scene& scene, bool settle);

}  // namespace powderflow::apps
