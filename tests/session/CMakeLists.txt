# Acceptance tests of gearbox rendering in closed loop:
# the simulation session with a gearbox, the simulated operator and the
# simulated lever, judged from the session result and the CSV log.
gearshift_test(gearshift_session_tests
  SOURCES gearbox_acceptance_test.cpp
    stability_acceptance_test.cpp fault_injection_test.cpp randomized_safety_test.cpp
    recorder_test.cpp live_session_test.cpp session_checks_test.cpp
    penetration_attribution_test.cpp
  LIBS gearshift_session gearshift_rig)

# Sessions on the simulated rig in process, on the wall clock at 1 kHz: each
# runs alone (RUN_SERIAL), as the veth ones do (tests/app/CMakeLists.txt).
# Beside the ripple identification's sweeps on 2 cores under ThreadSanitizer
# the rig missed readings and a gear's peak came out 7 % low.
add_executable(gearshift_bus_session_tests bus_session_test.cpp)
target_link_libraries(gearshift_bus_session_tests PRIVATE gearshift_session gearshift_rig
  GTest::gmock GTest::gtest_main)
target_include_directories(gearshift_bus_session_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
gearshift_test_code_options(gearshift_bus_session_tests)
gtest_discover_tests(gearshift_bus_session_tests DISCOVERY_TIMEOUT 120
  PROPERTIES ENVIRONMENT "GEARSHIFT_SOURCE_DIR=${PROJECT_SOURCE_DIR}" RUN_SERIAL TRUE)
