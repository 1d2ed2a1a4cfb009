gearshift_test(gearshift_render_tests
  SOURCES spring_wall_renderer_test.cpp gearbox_renderer_test.cpp
  LIBS gearshift_render WHOLE)
