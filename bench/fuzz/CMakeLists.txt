# libFuzzer targets (only with -DPOWDERFLOW_FUZZ=ON; run them with
# bench/fuzz/run_fuzzers.sh). The entry points are shared with
# tests/reliability/fuzz_regression_test.cpp.
foreach(target scene liggghts_dump h5md_reader)
  add_executable(fuzz_${target} fuzz_${target}.cpp fuzz_entry_points.cpp)
  target_link_libraries(fuzz_${target} PRIVATE powderflow::io)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
