// Which frames of a trajectory a subcommand visits: --frame k, --frames a:b
// (half-open, 0-based, either end may be omitted) and --every K.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace powderflow::apps {

// Frame indices in [a, b) stepping by every, all < num_frames. Throws with the
// expected form on bad text, on every < 1, and when nothing is selected.
std::vector<std::size_t> select_frames(const std::optional<std::string>& range, std::size_t every,
                                       std::size_t num_frames);

}  // namespace powderflow::apps
