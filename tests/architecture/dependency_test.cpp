// The one-way dependency direction (io <- sim, io <- analysis, io <- viz; apps
// on top) is the architecture; this test keeps it true by reading includes.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

std::vector<std::string> violations(const std::string& folder, const std::vector<std::string>& forbidden) {
  std::vector<std::string> found;
  const fs::path root = fs::path(POWDERFLOW_SOURCE_DIR) / folder;
  if (!fs::exists(root)) return found;
  const std::regex include_re(R"re(^\s*#\s*include\s*"([a-z_]+)/)re");
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (!entry.is_regular_file()) continue;
    const auto ext = entry.path().extension();
    if (ext != ".h" && ext != ".cpp") continue;
    std::ifstream in(entry.path());
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
      ++number;
      std::smatch m;
      if (!std::regex_search(line, m, include_re)) continue;
      for (const auto& f : forbidden) {
        if (m[1] == f) found.push_back(entry.path().string() + ":" + std::to_string(number) + ": " + line);
      }
    }
  }
  return found;
}

}  // namespace

TEST(Architecture, IoDependsOnNothingOfOurs) {
  EXPECT_EQ(violations("io", {"sim", "analysis", "viz", "apps"}), std::vector<std::string>{});
}

TEST(Architecture, SimDependsOnIoOnly) {
  EXPECT_EQ(violations("sim", {"analysis", "viz", "apps"}), std::vector<std::string>{});
}

TEST(Architecture, AnalysisDependsOnIoOnly) {
  EXPECT_EQ(violations("analysis", {"sim", "viz", "apps"}), std::vector<std::string>{});
}

TEST(Architecture, VizDependsOnIoOnly) {
  EXPECT_EQ(violations("viz", {"sim", "analysis", "apps"}), std::vector<std::string>{});
}

TEST(Architecture, TheCheckerSeesAViolation) {
  // The regex must match the include form used in the tree, or the tests above pass vacuously.
  const std::regex include_re(R"re(^\s*#\s*include\s*"([a-z_]+)/)re");
  std::smatch m;
  const std::string line = "#include \"sim/engine.h\"";
  ASSERT_TRUE(std::regex_search(line, m, include_re));
  EXPECT_EQ(m[1], "sim");
}
