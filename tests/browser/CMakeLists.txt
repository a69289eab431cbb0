# The viewer opened in headless Chromium (label: browser). Skipped (exit 77) without node, chromium or
# node_modules; scripts/setup.sh installs them.
add_test(NAME browser.viewer
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_viewer_test.sh $<TARGET_FILE:sceneflow> ${CMAKE_CURRENT_BINARY_DIR}/viewer)
set_tests_properties(browser.viewer PROPERTIES LABELS browser SKIP_RETURN_CODE 77 TIMEOUT 120)
