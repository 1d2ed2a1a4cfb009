file(GLOB GEARSHIFT_FIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
gearshift_test(gearshift_fit_tests
  SOURCES ${GEARSHIFT_FIT_TESTS}
  LIBS gearshift_fit)
