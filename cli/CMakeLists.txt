# cli/: the `vorex` command.
add_executable(vorex
  episode_flags.cc
  episodes.cc
  eval_command.cc
  fleet_command.cc
  main.cc
  runs_command.cc
  sim_command.cc
)
target_include_directories(vorex PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex PRIVATE
  vorex_sim vorex_server vorex_connect vorex_storage vorex_web_export CLI11::CLI11 nlohmann_json::nlohmann_json)
