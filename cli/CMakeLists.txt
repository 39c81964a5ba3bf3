# cli/: the `vorex` command.
add_executable(vorex
  main.cc
)
target_link_libraries(vorex PRIVATE vorex_sim vorex_server CLI11::CLI11 nlohmann_json::nlohmann_json)
