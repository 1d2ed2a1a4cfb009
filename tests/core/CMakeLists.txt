gearshift_test(gearshift_core_tests
  SOURCES spsc_ring_test.cpp random_test.cpp statistics_test.cpp text_test.cpp
  LIBS gearshift_core Threads::Threads fmt::fmt WHOLE)
