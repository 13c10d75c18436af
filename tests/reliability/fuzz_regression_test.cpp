// Replays every input kept in tests/data/fuzz_regressions/<target>/ (inputs
// that once crashed, hung or leaked under bench/fuzz) through the fuzzers' own
// entry points: each must end in success or the parser's clear error. An
// abort, a crash or a sanitizer report fails the test; so does a hang (each
// input must finish within the fuzzers' timeout).
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "bench/fuzz/fuzz_entry_points.h"

namespace powderflow::fuzz {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> inputs(const std::string& target) {
  const fs::path dir = fs::path(POWDERFLOW_SOURCE_DIR) / "tests/data/fuzz_regressions" / target;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file() && e.path().filename() != "README.md") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::vector<std::uint8_t> bytes_of(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

template <typename Entry>
void replay(const std::string& target, Entry&& entry) {
  const auto files = inputs(target);
  ASSERT_FALSE(files.empty()) << "no inputs for " << target;
  for (const auto& file : files) {
    SCOPED_TRACE(file.string());
    const auto data = bytes_of(file);
    const auto start = std::chrono::steady_clock::now();
    entry(data.data(), data.size());
    // The fuzzers run with -timeout=10; a regression input must be far quicker.
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 5.0);
  }
}

TEST(FuzzRegression, Scene) { replay("scene", scene_one_input); }

TEST(FuzzRegression, LiggghtsDump) {
  const std::string scratch = scratch_file("regression_liggghts_dump");
  replay("liggghts_dump", [&](const std::uint8_t* d, std::size_t n) { liggghts_dump_one_input(d, n, scratch); });
  fs::remove(scratch);
}

TEST(FuzzRegression, H5mdReader) {
  const std::string scratch = scratch_file("regression_h5md_reader");
  replay("h5md_reader", [&](const std::uint8_t* d, std::size_t n) { h5md_reader_one_input(d, n, scratch); });
  fs::remove(scratch);
}

}  // namespace
}  // namespace powderflow::fuzz
