# The live view's interoperability test (label "interop"): a real vorexd with --ws-listen, a real
# `vorex fleet`, and Foxglove's own WebSocket client from npm watching (run_ws_interop.sh, which
# installs the npm packages with `npm ci` from package-lock.json). Skipped (not failed) when node,
# npm or the packages cannot be had, unless VOREX_REQUIRE_INTEROP is set.
add_test(NAME ws_interop
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_ws_interop.sh $<TARGET_FILE:vorexd>
          $<TARGET_FILE:vorex> ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(ws_interop PROPERTIES LABELS interop SKIP_RETURN_CODE 77 TIMEOUT 600)
