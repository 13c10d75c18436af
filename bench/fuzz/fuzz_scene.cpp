// libFuzzer target; built and run by bench/fuzz/run_fuzzers.sh.
#include <cstddef>
#include <cstdint>
#include <string>

#include "bench/fuzz/fuzz_entry_points.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {

  powderflow::fuzz::scene_one_input(data, size);
  return 0;
}
