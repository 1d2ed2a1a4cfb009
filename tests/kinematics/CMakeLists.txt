gearshift_test(gearshift_kinematics_tests
  SOURCES spherical_lever_test.cpp
  LIBS gearshift_kinematics WHOLE)
