file(GLOB GEARSHIFT_EXTRACT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
gearshift_test(gearshift_extract_tests
  SOURCES ${GEARSHIFT_EXTRACT_TESTS}
  LIBS gearshift_extract gearshift_validation
  WHOLE)  # the extraction fixtures are shared by their suites
