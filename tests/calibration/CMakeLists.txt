# The calibration procedures on the simulated lever, whose truth is known
# (docs/calibration.md): each figure against the plant's own, the file
# format, the aborts.
gearshift_test(gearshift_calibration_tests
  SOURCES ripple_identification_test.cpp procedures_test.cpp
  LIBS gearshift_calibration gearshift_io)
