# The dashboard's HTTP server against a fake LiveControl and against a real
# LiveSession on loopback: tokens, malformed and fuzzed requests and bodies,
# slow and stalled clients, reads; and its request parser without sockets.
# The client is cpp-httplib's: Debian builds it as a compiled library with
# OpenSSL, zlib and Brotli support; its pkg-config file carries the macros
# that must match the library's class layout (httplib_abi.hpp), and the
# library itself.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
file(GLOB GEARSHIFT_SERVE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
if(GEARSHIFT_SERVE_TEST_SOURCES)
  gearshift_test(gearshift_serve_tests
    SOURCES ${GEARSHIFT_SERVE_TEST_SOURCES}
    LIBS gearshift_serve PkgConfig::CPP_HTTPLIB)
endif()
