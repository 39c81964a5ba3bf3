# Interoperability tests (label "interop"): vorex's exports read by independent readers from npm.
# mcap_sample writes a sample MCAP of every export topic from a simulated episode and the JSON of
# what it wrote; run_mcap_interop.sh installs the readers (npm ci from package-lock.json) and
# runs check_mcap.mjs on it. Skipped (not failed) when node, npm or the packages cannot be had,
# unless VOREX_REQUIRE_INTEROP is set.
add_executable(mcap_sample mcap_sample_main.cc)
target_link_libraries(mcap_sample PRIVATE vorex_mcap vorex_server vorex_sim
  nlohmann_json::nlohmann_json)
add_test(NAME mcap_interop
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_mcap_interop.sh $<TARGET_FILE:mcap_sample>
          ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(mcap_interop PROPERTIES LABELS interop SKIP_RETURN_CODE 77 TIMEOUT 600)

# `vorex export --mcap` of recorded `vorex sim --db` episodes, read by the same npm readers and
# checked against the database (run_export_interop.sh, check_export.mjs).
add_test(NAME export_interop
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_export_interop.sh $<TARGET_FILE:vorex>
          ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(export_interop PROPERTIES LABELS interop SKIP_RETURN_CODE 77 TIMEOUT 600)
