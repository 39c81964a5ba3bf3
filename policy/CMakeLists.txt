# policy/: the Strategy interface and every strategy. Depends on core/ only.
add_library(vorex_policy
  action_transform.cc
  cost_strategy.cc
  exploration_snapshot.cc
  information_gain.cc
  joint_planner.cc
  wall_prediction.cc
  nearest_strategy.cc
  observation.cc
  reward.cc
  rrt_strategy.cc
  candidates.cc
  strategy_factory.cc
  utility_strategy.cc
  voronoi_strategy.cc
)
target_include_directories(vorex_policy PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_policy PUBLIC vorex_core)

vorex_add_test(action_transform_test action_transform_test.cc vorex_policy)
vorex_add_test(candidates_test candidates_test.cc vorex_policy)
vorex_add_test(cost_strategy_test cost_strategy_test.cc vorex_policy)
vorex_add_test(exploration_snapshot_test exploration_snapshot_test.cc vorex_policy)
vorex_add_test(joint_planner_test joint_planner_test.cc vorex_policy)
vorex_add_test(nearest_strategy_test nearest_strategy_test.cc vorex_policy)
vorex_add_test(observation_test observation_test.cc vorex_policy)
vorex_add_test(reward_test reward_test.cc vorex_policy)
vorex_add_test(strategy_factory_test strategy_factory_test.cc vorex_policy)
vorex_add_test(rrt_strategy_test rrt_strategy_test.cc vorex_policy)
vorex_add_test(utility_strategy_test utility_strategy_test.cc vorex_policy)
vorex_add_test(voronoi_strategy_test voronoi_strategy_test.cc vorex_policy)
vorex_add_test(wall_prediction_test wall_prediction_test.cc vorex_policy)
add_subdirectory(learned)
