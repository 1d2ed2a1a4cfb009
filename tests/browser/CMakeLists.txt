# Browser tests: Playwright's playwright-core (npm, tests/browser/package.json,
# installed by scripts/install-deps.sh) driving Debian's Chromium headless
# against `gearshift serve` on loopback and against the report opened from
# disk. Screenshots go to <build>/test-artifacts/browser/.
file(GLOB GEARSHIFT_BROWSER_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.test.mjs)
if(GEARSHIFT_BROWSER_TESTS)
  find_program(GEARSHIFT_NODE node REQUIRED)
  foreach(test_file IN LISTS GEARSHIFT_BROWSER_TESTS)
    get_filename_component(name ${test_file} NAME_WE)
    # Not in the ThreadSanitizer tree: `gearshift report` runs on one thread
    # (46 s there, the demo session's stability experiments), and the
    # dashboard's threads are raced there by tests/serve (real sockets,
    # concurrent clients, a real LiveSession) at a fraction of a browser's cost.
    if(GEARSHIFT_SANITIZE_THREAD)
      continue()
    endif()
    add_test(NAME browser_${name}
             COMMAND ${GEARSHIFT_NODE} --test --test-reporter=spec ${test_file})
    # The report's page is what the browser judges; the report is made by
    # the optimized binary where the build names one (`make test-asan`:
    # the demo session's stability experiments took most of the test under
    # ASan, and tests/report runs `report` there).
    set(cli $<TARGET_FILE:gearshift>)
    if(name STREQUAL "report" AND GEARSHIFT_RIG_CLI)
      set(cli ${GEARSHIFT_RIG_CLI})
    endif()
    set_tests_properties(browser_${name} PROPERTIES
      ENVIRONMENT "GEARSHIFT_CLI=${cli};GEARSHIFT_SOURCE_DIR=${PROJECT_SOURCE_DIR};GEARSHIFT_ARTIFACTS=${CMAKE_BINARY_DIR}/test-artifacts/browser"
      TIMEOUT 300 COST 5000)
  endforeach()
endif()
