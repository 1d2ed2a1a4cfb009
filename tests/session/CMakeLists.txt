# Acceptance tests of gearbox rendering in closed loop:
# the simulation session with a gearbox, the simulated operator and the
# simulated lever, judged from the session result and the CSV log.
gearshift_test(gearshift_session_tests
  SOURCES gearbox_acceptance_test.cpp ripple_identification_test.cpp
    stability_acceptance_test.cpp fault_injection_test.cpp randomized_safety_test.cpp
    recorder_test.cpp live_session_test.cpp session_checks_test.cpp
    penetration_attribution_test.cpp
    bus_session_test.cpp
  LIBS gearshift_session gearshift_rig)
