gearshift_test(gearshift_estimation_tests
  SOURCES
    backward_difference_test.cpp
    anti_spike_test.cpp
    foaw_test.cpp
    estimator_factory_test.cpp
  LIBS gearshift_estimation WHOLE)
