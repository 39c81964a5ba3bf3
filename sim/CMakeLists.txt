# sim/: ground-truth worlds, the LiDAR model, kinematics, the in-process episode runner.
add_library(vorex_sim
  episode_runner.cc
  kinematics.cc
  lidar.cc
  oracle_strategy.cc
  planner_oracle.cc
  wall_peek.cc
  truth_strategies.cc
  world.cc
)
target_include_directories(vorex_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_sim
  PUBLIC vorex_core vorex_policy vorex_client
  PRIVATE opencv::imgproc opencv::core)

vorex_add_test(world_test world_test.cc vorex_sim)
vorex_add_test(lidar_test lidar_test.cc vorex_sim)
vorex_add_test(kinematics_test kinematics_test.cc vorex_sim)
vorex_add_test(oracle_strategy_test oracle_strategy_test.cc vorex_sim)
vorex_add_test(planner_oracle_test planner_oracle_test.cc vorex_sim)
