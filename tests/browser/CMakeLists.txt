# Browser test of the operator display, label `browser`: Debian's chromium driven by
# playwright-core (npm, installed into the build tree from the lock file) under node.
if(NOT TARGET needle_insertion OR NOT TARGET needle_display_page)
  return()
endif()
find_program(NODE_PROGRAM node)
find_program(NPM_PROGRAM npm)
if(NOT NODE_PROGRAM OR NOT NPM_PROGRAM)
  message(STATUS "tests/browser: node/npm not found (toolchains/install-deps.sh); browser test not added")
  return()
endif()
set(browser_dir ${PROJECT_BINARY_DIR}/tests/browser)
add_custom_command(
  OUTPUT ${browser_dir}/npm/node_modules/playwright-core/package.json
  COMMAND ${CMAKE_COMMAND} -E make_directory ${browser_dir}/npm
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_LIST_DIR}/package.json ${CMAKE_CURRENT_LIST_DIR}/package-lock.json ${browser_dir}/npm
  COMMAND ${NPM_PROGRAM} ci --prefix ${browser_dir}/npm --no-audit --no-fund --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${browser_dir}/npm/node_modules/playwright-core/package.json
  DEPENDS ${CMAKE_CURRENT_LIST_DIR}/package.json ${CMAKE_CURRENT_LIST_DIR}/package-lock.json
  COMMENT "npm ci: playwright-core for the display's browser test"
  VERBATIM)
add_custom_target(needle_browser_test_deps ALL DEPENDS ${browser_dir}/npm/node_modules/playwright-core/package.json)
add_test(NAME display_browser
  COMMAND ${NODE_PROGRAM} ${CMAKE_CURRENT_LIST_DIR}/display_browser_test.mjs
          --runner $<TARGET_FILE:needle_insertion>
          --node-modules ${browser_dir}/npm/node_modules
          --scenario ${CMAKE_CURRENT_LIST_DIR}/occlusion_hold.json
          --gp-params ${PROJECT_SOURCE_DIR}/tests/data/closed_loop_gp_parameters.json
          --artifacts ${browser_dir}/artifacts)
# 77: chromium cannot start on this machine (reported as skipped, with the reason).
set_tests_properties(display_browser PROPERTIES LABELS "browser" TIMEOUT 240 SKIP_RETURN_CODE 77)
