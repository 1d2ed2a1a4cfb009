gearshift_test(gearshift_stability_tests
  SOURCES
    passivity_check_test.cpp
    port_energy_test.cpp
    methods_test.cpp
    method_ranges_test.cpp
  LIBS gearshift_stability WHOLE)
