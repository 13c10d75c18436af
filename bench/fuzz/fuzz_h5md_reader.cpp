// libFuzzer target; built and run by bench/fuzz/run_fuzzers.sh.
#include <cstddef>
#include <cstdint>
#include <string>

#include "bench/fuzz/fuzz_entry_points.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string scratch = powderflow::fuzz::scratch_file("h5md_reader");
  powderflow::fuzz::h5md_reader_one_input(data, size, scratch);
  return 0;
}
