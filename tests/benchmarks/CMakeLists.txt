# Google Benchmark micro-benchmarks of the pipeline stages (GRASPABILITY_BUILD_BENCHMARKS=ON).
find_package(benchmark REQUIRED)
add_executable(graspability_microbench bench_stages.cpp)
target_link_libraries(graspability_microbench PRIVATE graspability graspability_synthetic
  benchmark::benchmark_main)
