# client/: the robot-side stack (local map, planner, follower, goal executor) and the decision
# service interface the robot talks to (decision_service.h, header-only).
add_library(vorex_client
  path_follower.cc
  robot_stack.cc
)
target_include_directories(vorex_client PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_client PUBLIC vorex_core)

# Transport security (client/tls.h, client/keystore.h): TLS contexts for both ends and the
# SROS2-layout keystore `vorex keys` makes, with OpenSSL.
find_package(OpenSSL REQUIRED)
find_package(Boost 1.74 REQUIRED)
add_library(vorex_tls keystore.cc tls.cc)
target_include_directories(vorex_tls PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_tls PUBLIC OpenSSL::SSL OpenSSL::Crypto Boost::headers)
vorex_add_test(keystore_test keystore_test.cc vorex_tls)

# The connection library: one robot's link to vorexd (TCP; DDS when built), the typed session
# over it, and the simulated fleet as a DecisionService over many such sessions.
find_package(Boost 1.74 REQUIRED)
add_library(vorex_connect
  open_link.cc
  remote_fleet.cc
  robot_client.cc
  tcp_link.cc
)
target_include_directories(vorex_connect PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_connect PUBLIC vorex_client vorex_wire vorex_dds_link vorex_tls
  Boost::headers)
target_compile_definitions(vorex_connect PRIVATE VOREX_HAVE_DDS=1)

vorex_add_test(path_follower_test path_follower_test.cc vorex_client)
vorex_add_test(robot_stack_test robot_stack_test.cc vorex_client)

# The DDS link (client/dds_link.h): Cyclone DDS with ROS 2 types, one participant per robot.
add_library(vorex_dds_link dds_link.cc)
target_include_directories(vorex_dds_link PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_dds_link PUBLIC vorex_dds)
