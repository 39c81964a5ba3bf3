# policy/: the Strategy interface and every strategy. Depends on core/ only.
add_library(vorex_policy
  strategy_factory.cc
)
target_include_directories(vorex_policy PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_policy PUBLIC vorex_core)
