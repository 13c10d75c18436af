# Benchmarks print their figures; they are not tests.
add_executable(render_bench render_bench.cpp)
target_link_libraries(render_bench PRIVATE powderflow::viz)
add_executable(bench_h5md_throughput h5md_throughput.cpp)
target_link_libraries(bench_h5md_throughput PRIVATE powderflow::io)
add_executable(bench_analysis_throughput analysis_throughput.cpp)
target_link_libraries(bench_analysis_throughput PRIVATE powderflow::analysis OpenMP::OpenMP_CXX)
add_executable(bench_coverage_accuracy coverage_accuracy.cpp)
target_link_libraries(bench_coverage_accuracy PRIVATE powderflow::analysis)
