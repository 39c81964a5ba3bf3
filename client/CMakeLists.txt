# client/: the robot-side stack (local map, planner, follower, goal executor) and the decision
# service interface the robot talks to (decision_service.h, header-only).
add_library(vorex_client
  path_follower.cc
  robot_stack.cc
)
target_include_directories(vorex_client PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_client PUBLIC vorex_core vorex_policy)

vorex_add_test(path_follower_test path_follower_test.cc vorex_client)
vorex_add_test(robot_stack_test robot_stack_test.cc vorex_client)
