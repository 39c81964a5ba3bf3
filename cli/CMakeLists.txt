# cli/: the `vorex` command.

# `vorex train` and the trainer's episode loop (simulator + coordinator around the learned
# strategy), a library so that tests/learning_test.cc and bench/train_bench.cc link it too.
add_library(vorex_training
  train_command.cc
  training_env.cc
  wall_train.cc
)
target_include_directories(vorex_training PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_training PUBLIC vorex_learned vorex_sim vorex_server vorex_storage
  CLI11::CLI11)

# The paired bootstrap of `vorex eval --compare`, a library so that its unit test links it.
add_library(vorex_paired_stats paired_stats.cc)
target_include_directories(vorex_paired_stats PUBLIC ${PROJECT_SOURCE_DIR})
vorex_add_test(paired_stats_test paired_stats_test.cc vorex_paired_stats)

add_executable(vorex
  ctl_command.cc
  episode_flags.cc
  episodes.cc
  eval_command.cc
  export_command.cc
  fleet_command.cc
  keys_command.cc
  main.cc
  runs_command.cc
  sim_command.cc
  tune_command.cc
)
target_include_directories(vorex PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex PRIVATE
  vorex_paired_stats vorex_training vorex_sim vorex_server vorex_connect vorex_storage vorex_web_export vorex_mcap_export vorex_report CLI11::CLI11 nlohmann_json::nlohmann_json)
