file(GLOB GEARSHIFT_CIA402_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
list(FILTER GEARSHIFT_CIA402_TEST_SOURCES EXCLUDE REGEX "_alloc_test\\.cpp$")
gearshift_test(gearshift_cia402_tests
  SOURCES ${GEARSHIFT_CIA402_TEST_SOURCES}
  LIBS gearshift_cia402 WHOLE)

# Replaces the global allocation functions, so it must be its own executable.
gearshift_test(gearshift_cia402_allocation_tests
  SOURCES axis_alloc_test.cpp
  LIBS gearshift_cia402)
