# server/: the coordinator (merged map, strategy, episode; no network in it).
add_library(vorex_server
  coordinator.cc
)
target_include_directories(vorex_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_server PUBLIC vorex_core vorex_policy vorex_client)

vorex_add_test(coordinator_test coordinator_test.cc vorex_server)
