# The dashboard's HTTP server against a fake LiveControl and against a real
# LiveSession on loopback: tokens, malformed and fuzzed bodies, reads.
file(GLOB GEARSHIFT_SERVE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
if(GEARSHIFT_SERVE_TEST_SOURCES)
  gearshift_test(gearshift_serve_tests
    SOURCES ${GEARSHIFT_SERVE_TEST_SOURCES}
    LIBS gearshift_serve)
endif()
