#include "viz/display.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <string>

namespace powderflow::viz {
namespace {

// Runs first: ensure_display() keeps the Xvfb it starts for the process.
TEST(EnsureDisplay, WithoutXvfbSaysWhatToInstall) {
  ::setenv("DISPLAY", ":65000", 1);  // nothing listens there
  const std::string path = getenv("PATH");
  ::setenv("PATH", std::filesystem::temp_directory_path().c_str(), 1);
  try {
    ensure_display();
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("apt-get install xvfb"), std::string::npos) << e.what();
  }
  ::setenv("PATH", path.c_str(), 1);
}

TEST(EnsureDisplay, StartsXvfbWhenTheDisplayIsUnreachable) {
  ::setenv("DISPLAY", ":65000", 1);
  ensure_display();
  const std::string display = getenv("DISPLAY");
  EXPECT_NE(display, ":65000");
  EXPECT_EQ(display.front(), ':');
  EXPECT_TRUE(std::filesystem::exists("/tmp/.X11-unix/X" + display.substr(1))) << display;
}

}  // namespace
}  // namespace powderflow::viz
