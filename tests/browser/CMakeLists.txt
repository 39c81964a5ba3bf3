# The HTML report in a real browser (label "interop"): run_report_browser.sh records a run with
# vorexd + `vorex fleet` (step metrics, cells, map snapshots) and two with `vorex sim --db`,
# writes their report with report_sample, and has check_report.mjs load it in headless Chromium
# over the DevTools protocol (chrome-remote-interface, `npm ci` from package-lock.json) with the
# network off. Skipped (not failed) when chromium, node, npm or the package cannot be had,
# unless VOREX_REQUIRE_INTEROP is set.
add_executable(report_sample report_sample_main.cc)
target_link_libraries(report_sample PRIVATE vorex_report)
add_test(NAME report_browser
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_report_browser.sh $<TARGET_FILE:report_sample>
          $<TARGET_FILE:vorex> $<TARGET_FILE:vorexd> ${CMAKE_CURRENT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(report_browser PROPERTIES LABELS interop SKIP_RETURN_CODE 77 TIMEOUT 600)
