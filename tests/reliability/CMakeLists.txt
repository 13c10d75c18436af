# Reliability: fuzz regressions, faults (kill, disk full, overwrite, bad
# input), instability and memory limits, mostly against the real program.
# Guarantees and the tests that prove them: docs/reliability.md.
add_library(reliability_support STATIC run_program.cpp trajectory_fixture.cpp)
target_link_libraries(reliability_support PUBLIC GTest::gtest)
target_compile_definitions(reliability_support PUBLIC
  POWDERFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  POWDERFLOW_BINARY="$<TARGET_FILE:powderflow>")
target_include_directories(reliability_support PUBLIC ${PROJECT_SOURCE_DIR})

powderflow_add_test(fuzz_regression_test LABEL regression
  SOURCES fuzz_regression_test.cpp ${PROJECT_SOURCE_DIR}/bench/fuzz/fuzz_entry_points.cpp
  LIBS powderflow::io)
powderflow_add_test(kill_restart_test LABEL verification SOURCES kill_restart_test.cpp
  LIBS reliability_support powderflow::io)
powderflow_add_test(disk_full_test LABEL verification SOURCES disk_full_test.cpp
  LIBS reliability_support powderflow::io)
powderflow_add_test(overwrite_test LABEL unit SOURCES overwrite_test.cpp LIBS reliability_support)
powderflow_add_test(bad_input_test LABEL unit SOURCES bad_input_test.cpp
  LIBS reliability_support hdf5::hdf5)
powderflow_add_test(instability_test LABEL verification SOURCES instability_test.cpp
  LIBS reliability_support powderflow::io powderflow::sim)
powderflow_add_test(memory_limit_test LABEL unit SOURCES memory_limit_test.cpp
  LIBS reliability_support powderflow::io powderflow::sim)
