# Google Benchmark targets: `make bench` or build/release/bench/vorex_bench.
add_executable(vorex_bench
  core_bench.cc
  episode_bench.cc
  storage_bench.cc
)
target_include_directories(vorex_bench PRIVATE ${PROJECT_SOURCE_DIR})
# The coordinator round benchmark (core_bench.cc) serves the learned strategies (vorex_learned)
# and places its fleet as the round-trip benchmark does (bench/soak_fleet.h: vorex_connect).
target_link_libraries(vorex_bench PRIVATE vorex_sim vorex_server vorex_learned vorex_connect
  vorex_storage benchmark::benchmark_main)

# The goal-request round trip through a real vorexd (TCP and DDS): a program of its own, as it
# starts the daemon and a fleet of client threads.
add_executable(vorex_roundtrip_bench roundtrip_bench.cc)
target_include_directories(vorex_roundtrip_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_roundtrip_bench PRIVATE vorex_connect vorex_sim CLI11::CLI11)
target_compile_definitions(vorex_roundtrip_bench PRIVATE VOREXD="$<TARGET_FILE:vorexd>"
  VOREX_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy")
add_dependencies(vorex_roundtrip_bench vorexd)

# Training speed of the learned strategies (links torch through vorex_training).
add_executable(vorex_train_bench train_bench.cc)
target_include_directories(vorex_train_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_train_bench PRIVATE vorex_training benchmark::benchmark_main)

# The soak: a fleet against one vorexd for half an hour, memory and round trip per minute
# (bench/soak_fleet.h; tests/soak_test.cc runs it for half a minute).
add_executable(vorex_soak_bench soak_bench.cc)
target_include_directories(vorex_soak_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_soak_bench PRIVATE vorex_connect vorex_sim CLI11::CLI11)
target_compile_definitions(vorex_soak_bench PRIVATE VOREXD="$<TARGET_FILE:vorexd>")
add_dependencies(vorex_soak_bench vorexd)
