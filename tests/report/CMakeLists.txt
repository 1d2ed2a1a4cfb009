# The report's data and its HTML/PNG output.
file(GLOB GEARSHIFT_REPORT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
if(GEARSHIFT_REPORT_TEST_SOURCES)
  gearshift_test(gearshift_report_tests
    SOURCES ${GEARSHIFT_REPORT_TEST_SOURCES}
    LIBS gearshift_report)
  add_dependencies(gearshift_report_tests gearshift)
  target_compile_definitions(gearshift_report_tests PRIVATE
    GEARSHIFT_CLI_PATH="$<TARGET_FILE:gearshift>")
endif()
