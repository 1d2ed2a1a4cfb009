gearshift_test(gearshift_gearbox_tests
  SOURCES branch_play_test.cpp curve_test.cpp state_machines_test.cpp sync_release_test.cpp
  LIBS gearshift_gearbox WHOLE)
