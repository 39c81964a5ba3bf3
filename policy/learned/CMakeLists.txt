# policy/learned/: the learned strategies and their trainer. The only target that links libtorch;
# its public headers (learned_strategies.h, learned_config.h, trainer.h, decision_step.h) do not
# include torch, so nothing else in the build compiles torch headers. networks.h is internal.
find_package(Torch REQUIRED)

add_library(vorex_learned
  decision_step.cc
  learned_config.cc
  learned_strategy.cc
  networks.cc
  pointer_network.cc
  pointer_trainer.cc
  trainer.cc
  wall_model.cc
)
target_include_directories(vorex_learned PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_learned PUBLIC vorex_policy PRIVATE ${TORCH_LIBRARIES}
  nlohmann_json::nlohmann_json)
target_compile_definitions(vorex_learned PRIVATE
  VOREX_POLICY_DIR="${PROJECT_SOURCE_DIR}/policies")
# Torch's headers trip -Wpedantic / -Wextra; they are system headers here.
target_include_directories(vorex_learned SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})

# vorex_add_torch_test(NAME SOURCE LIBS...): a unit test that links torch. Labelled "torch", not
# "unit", and not part of `unit_tests`: the sanitizer build does not build or run it.
function(vorex_add_torch_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest_main GTest::gmock)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120
    PROPERTIES LABELS torch ENVIRONMENT "VOREX_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

vorex_add_torch_test(learned_test learned_test.cc vorex_learned)
target_include_directories(learned_test SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
target_link_libraries(learned_test PRIVATE ${TORCH_LIBRARIES})

vorex_add_torch_test(pointer_test pointer_test.cc vorex_learned)
target_include_directories(pointer_test SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
target_link_libraries(pointer_test PRIVATE ${TORCH_LIBRARIES})

vorex_add_torch_test(wall_model_test wall_model_test.cc vorex_learned)
target_include_directories(wall_model_test SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
target_link_libraries(wall_model_test PRIVATE ${TORCH_LIBRARIES})
