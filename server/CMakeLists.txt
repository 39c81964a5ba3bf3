# server/: the coordinator (merged map, strategy, episode; no network in it), the fleet hub
# (sessions, checks, storage) and the daemon vorexd around them (TCP; DDS when built).
find_package(spdlog REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)

add_library(vorex_server
  coordinator.cc
)
target_include_directories(vorex_server PUBLIC ${PROJECT_SOURCE_DIR})
# vorex_wire: the checkpoint form of its state (proto/episode_state.proto).
target_link_libraries(vorex_server PUBLIC vorex_core vorex_policy vorex_client vorex_wire)

# The daemon's parts, apart from the coordinator so that `vorex sim` does not link them.
add_library(vorex_daemon
  daemon_config.cc
  decision_hub.cc
  operator_commands.cc
  episode_checkpoint.cc
  tcp_server.cc
)
target_include_directories(vorex_daemon PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_daemon PUBLIC
  vorex_server vorex_wire vorex_storage vorex_tls spdlog::spdlog Boost::headers
  Threads::Threads yaml-cpp)

# The live view (server/foxglove_ws.h): the Foxglove WebSocket protocol with Boost.Beast (header
# only), publishing the ROS 2 topics of proto/ros2_messages.h (the MCAP export's too). Its own target,
# so that the hub knows only the LiveView interface.
add_library(vorex_live_view foxglove_ws.cc)
target_include_directories(vorex_live_view PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_live_view PUBLIC vorex_daemon vorex_ros2_messages
  PRIVATE nlohmann_json::nlohmann_json)

add_executable(vorexd vorexd_main.cc)
# vorex_learned (torch) is linked into the executable only, so that the hub's unit tests (and
# the ASan build, which builds them) stay free of libtorch.
target_link_libraries(vorexd PRIVATE vorex_daemon vorex_live_view vorex_dds_transport vorex_learned
  CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(vorexd PRIVATE VOREX_HAVE_DDS=1 VOREX_HAVE_LEARNED=1)

vorex_add_test(coordinator_test coordinator_test.cc vorex_server)
vorex_add_test(decision_hub_test decision_hub_test.cc vorex_daemon)
vorex_add_test(tcp_server_test tcp_server_test.cc vorex_daemon)
vorex_add_test(operator_commands_test operator_commands_test.cc vorex_daemon)
vorex_add_test(foxglove_ws_test foxglove_ws_test.cc vorex_live_view nlohmann_json::nlohmann_json)
# GCC 12 at -O2 with the sanitizers warns falsely inside Boost 1.74 Beast's HTTP parser
# (basic_parser::content_length_unchecked returning boost::none: "may be used uninitialized").
set_source_files_properties(foxglove_ws.cc foxglove_ws_test.cc PROPERTIES
  COMPILE_OPTIONS -Wno-maybe-uninitialized)

# The DDS transport (server/dds_transport.h): DDS robots as FleetHub sessions.
add_library(vorex_dds_transport dds_transport.cc)
target_include_directories(vorex_dds_transport PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_dds_transport PUBLIC vorex_dds vorex_core Threads::Threads)
