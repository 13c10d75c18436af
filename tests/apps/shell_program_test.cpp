// The end-to-end tests' scratch folders: made empty, removed after a passing test.
#include "tests/apps/shell_program.h"

#include <gtest/gtest.h>

#include <type_traits>

namespace powderflow {
namespace {

namespace fs = std::filesystem;
using apps_test::Scratch;

// A temporary would remove its folder as soon as the path was taken from it.
static_assert(std::is_convertible_v<const Scratch&, const fs::path&>);
static_assert(!std::is_convertible_v<Scratch&&, const fs::path&>);

TEST(Scratch, StartsEmptyAndIsRemovedWhenThePassingTestEnds) {
  fs::path kept;
  {
    const Scratch first("scratch", "folder");
    kept = first;
    std::ofstream(first / "left over") << "from before";
  }
  EXPECT_FALSE(fs::exists(kept)) << "no failure so far: removed with its contents";
  fs::create_directories(kept);
  std::ofstream(kept / "left over") << "from a run that failed";
  {
    const Scratch again("scratch", "folder");
    EXPECT_EQ(fs::path(again), kept);
    EXPECT_NE(fs::path(again).filename().string().find(' '), std::string::npos) << "names hold a space";
    EXPECT_TRUE(fs::is_directory(again));
    EXPECT_TRUE(fs::is_empty(again)) << "what a failed run kept is cleared";
  }
  EXPECT_FALSE(fs::exists(kept));
}

}  // namespace
}  // namespace powderflow
