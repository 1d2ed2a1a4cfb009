# Validation: the replay of a recording on a rendered profile and the
# comparison with the recorded force (docs/validation.md).
gearshift_test(gearshift_validation_tests
  SOURCES replay_test.cpp
  LIBS gearshift_validation)
