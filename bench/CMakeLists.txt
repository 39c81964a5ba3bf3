# Google Benchmark targets: `make bench` or build/release/bench/vorex_bench.
add_executable(vorex_bench
  core_bench.cc
  episode_bench.cc
)
target_include_directories(vorex_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_bench PRIVATE vorex_sim vorex_server benchmark::benchmark_main)
