# A program that embeds gearshift, as a user's project would: built by
# scripts/test-consumer.sh against an install tree (find_package), with
# strict flags and release flags of its own that gearshift must not change.
cmake_minimum_required(VERSION 3.25)
project(gearshift_consumer LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

# GEARSHIFT_SOURCE_DIR set: gearshift as a subproject (add_subdirectory),
# configured only, to check what it leaves of this project's settings.
if(GEARSHIFT_SOURCE_DIR)
  set(flags_before "${CMAKE_CXX_FLAGS_RELEASE}")
  add_subdirectory(${GEARSHIFT_SOURCE_DIR} gearshift)
  if(NOT CMAKE_CXX_FLAGS_RELEASE STREQUAL flags_before)
    message(FATAL_ERROR "gearshift changed CMAKE_CXX_FLAGS_RELEASE: '${flags_before}' -> '${CMAKE_CXX_FLAGS_RELEASE}'")
  endif()
  get_property(cached_flags CACHE CMAKE_CXX_FLAGS_RELEASE PROPERTY VALUE)
  if(NOT cached_flags STREQUAL flags_before)
    message(FATAL_ERROR "gearshift changed the cached CMAKE_CXX_FLAGS_RELEASE: '${cached_flags}'")
  endif()
  foreach(unwanted gearshift gearshift_bench gearshift_core_tests)
    if(TARGET ${unwanted})
      message(FATAL_ERROR "gearshift as a subproject defines '${unwanted}' by default")
    endif()
  endforeach()
  if(NOT TARGET gearshift::gearshift OR NOT TARGET gearshift::session)
    message(FATAL_ERROR "gearshift as a subproject defines no gearshift::gearshift / gearshift::session")
  endif()
else()
  find_package(gearshift 0.1 REQUIRED)
endif()

add_executable(consumer main.cpp)
target_compile_options(consumer PRIVATE -Wall -Wextra -Wold-style-cast -Werror)
target_link_libraries(consumer PRIVATE gearshift::gearshift)
