// cpp-httplib as Debian builds it: a compiled library (libcpp-httplib.so)
// whose classes were compiled with OpenSSL, zlib and Brotli support
// (/usr/lib/x86_64-linux-gnu/pkgconfig/cpp-httplib.pc, "Cflags"). Those
// macros change the layout of httplib::Request and the client classes, so
// every file that includes the header must define them exactly as the library
// was built, or it reads the library's objects with the wrong layout.
// tests/serve/CMakeLists.txt passes them (pkg-config) to the tests, which use
// its client; this header defines them as well for any file compiled without
// those flags. Include this instead of <httplib.h>.
#pragma once

#ifndef CPPHTTPLIB_OPENSSL_SUPPORT
#define CPPHTTPLIB_OPENSSL_SUPPORT 1
#endif
#ifndef CPPHTTPLIB_ZLIB_SUPPORT
#define CPPHTTPLIB_ZLIB_SUPPORT 1
#endif
#ifndef CPPHTTPLIB_BROTLI_SUPPORT
#define CPPHTTPLIB_BROTLI_SUPPORT 1
#endif

#include <httplib.h>
