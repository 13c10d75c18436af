// Outputs are never replaced silently: a command lists the files it would
// write and refuses, before writing anything, when one exists without --force.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <vector>

namespace powderflow::apps {

inline void refuse_existing(const std::vector<std::filesystem::path>& outputs, bool force) {
  if (force) return;
  for (const auto& p : outputs) {
    if (std::filesystem::exists(p)) {
      throw std::runtime_error(p.string() + ": exists; pass --force to overwrite it");
    }
  }
}

}  // namespace powderflow::apps
