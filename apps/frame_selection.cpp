#include "apps/frame_selection.h"

#include <charconv>
#include <stdexcept>

namespace powderflow::apps {
namespace {

std::size_t parse_index(const std::string& text, const std::string& whole) {
  std::size_t value = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || ptr != text.data() + text.size()) {
    throw std::runtime_error("--frames: expected a:b with 0-based frame indices (a:b, a:, :b), got '" +
                             whole + "'");
  }
  return value;
}

}  // namespace

std::vector<std::size_t> select_frames(const std::optional<std::string>& range, std::size_t every,
                                       std::size_t num_frames) {
  if (every < 1) throw std::runtime_error("--every: expected a positive integer");
  std::size_t first = 0, last = num_frames;
  if (range) {
    const auto colon = range->find(':');
    if (colon == std::string::npos) {
      first = parse_index(*range, *range);
      last = first + 1;
    } else {
      const std::string a = range->substr(0, colon), b = range->substr(colon + 1);
      if (!a.empty()) first = parse_index(a, *range);
      if (!b.empty()) last = parse_index(b, *range);
    }
  }
  if (last > num_frames) last = num_frames;
  std::vector<std::size_t> frames;
  for (std::size_t k = first; k < last; k += every) frames.push_back(k);
  if (frames.empty()) {
    throw std::runtime_error("no frames selected: the trajectory has " + std::to_string(num_frames) +
                             " frames (0.." + std::to_string(num_frames == 0 ? 0 : num_frames - 1) + ")" +
                             (range ? ", asked for '" + *range + "'" : std::string()));
  }
  return frames;
}

}  // namespace powderflow::apps
