# The calibration procedures on the simulated lever, whose truth is known
# (docs/calibration.md): each figure against the plant's own, the file
# format, the aborts. One process (WHOLE): the suites' shared calibrations
# (SetUpTestSuite) run once, not once per test (under ASan a `calibrate all`
# takes ~5 s).
gearshift_test(gearshift_calibration_tests
  SOURCES ripple_identification_test.cpp procedures_test.cpp
  LIBS gearshift_calibration gearshift_io
  WHOLE)
