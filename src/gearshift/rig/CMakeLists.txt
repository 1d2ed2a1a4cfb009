# The simulated rig: two simulated AKD drives (CiA 402 over CoE) whose
# motors are the axes of the simulated lever, with the simulated operator
# on the knob, served on a network interface (docs/rig.md).
file(GLOB GEARSHIFT_RIG_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(gearshift_rig STATIC ${GEARSHIFT_RIG_SOURCES})
target_link_libraries(gearshift_rig PUBLIC gearshift_ethercat_sim gearshift_cia402 gearshift_akd
  gearshift_sim gearshift_session gearshift_io fmt::fmt nlohmann_json::nlohmann_json)
