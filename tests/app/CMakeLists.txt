# End-to-end tests of the CLI binary (exit codes, one-line errors, JSON,
# deterministic logs).
# The calibration commands start no thread (calibrate, device compare,
# identify --recording): not built in the TSan tree, as their tests would not
# run there.
set(GEARSHIFT_CLI_TEST_SOURCES cli_test.cpp ethercat_cli_test.cpp rig_cli_test.cpp
    run_cli_test.cpp serve_safety_test.cpp value_bounds_cli_test.cpp)
if(NOT GEARSHIFT_SANITIZE_THREAD)
  list(APPEND GEARSHIFT_CLI_TEST_SOURCES calibrate_cli_test.cpp)
endif()
gearshift_test(gearshift_cli_tests
  SOURCES ${GEARSHIFT_CLI_TEST_SOURCES}
  LIBS gearshift_io gearshift_report nlohmann_json::nlohmann_json)
add_dependencies(gearshift_cli_tests gearshift)
target_compile_definitions(gearshift_cli_tests PRIVATE
  GEARSHIFT_CLI_PATH="$<TARGET_FILE:gearshift>")
# The optimized binary, for fixtures and long outcome checks
# (testing_support::optimized_cli_or): `make test-asan` names it.
if(GEARSHIFT_RIG_CLI)
  target_compile_definitions(gearshift_cli_tests PRIVATE
    GEARSHIFT_OPTIMIZED_CLI_PATH="${GEARSHIFT_RIG_CLI}")
endif()

# A haptic session on EtherCAT against the simulated rig over veth (root).
# Not in the TSan tree: its threads are the CLI's, which the in-process
# device and rig tests cover there. Each test runs alone (RUN_SERIAL): a
# 4 kHz control thread and the rig's beside the suite's other processes on
# 2 cores would test the machine's scheduler, not the bus path.
if(NOT GEARSHIFT_SANITIZE_THREAD)
  add_executable(gearshift_rig_session_tests rig_session_test.cpp)
  set_target_properties(gearshift_rig_session_tests PROPERTIES UNITY_BUILD ${GEARSHIFT_UNITY_BUILD})
  target_link_libraries(gearshift_rig_session_tests PRIVATE gearshift_io
    nlohmann_json::nlohmann_json GTest::gmock GTest::gtest_main)
  target_include_directories(gearshift_rig_session_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  gearshift_test_code_options(gearshift_rig_session_tests)
  add_dependencies(gearshift_rig_session_tests gearshift)
  target_compile_definitions(gearshift_rig_session_tests PRIVATE
    GEARSHIFT_CLI_PATH="$<TARGET_FILE:gearshift>")
  # The simulated rig runs on this binary when given (rig_session_test.cpp).
  set(GEARSHIFT_RIG_CLI "" CACHE FILEPATH "The gearshift binary that serves the simulated rig in the rig session tests (empty: this tree's)")
  if(GEARSHIFT_RIG_CLI)
    target_compile_definitions(gearshift_rig_session_tests PRIVATE
      GEARSHIFT_RIG_CLI_PATH="${GEARSHIFT_RIG_CLI}")
  endif()
  gtest_discover_tests(gearshift_rig_session_tests DISCOVERY_TIMEOUT 120
    PROPERTIES ENVIRONMENT "GEARSHIFT_SOURCE_DIR=${PROJECT_SOURCE_DIR}" RUN_SERIAL TRUE)
endif()
