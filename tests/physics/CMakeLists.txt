file(GLOB GEARSHIFT_PHYSICS_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
gearshift_test(gearshift_physics_tests
  SOURCES ${GEARSHIFT_PHYSICS_TESTS}
  LIBS gearshift_physics gearshift_io WHOLE)
