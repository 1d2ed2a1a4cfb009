# CiA 402 (IEC 61800-7-201): the statusword/controlword codec, the master's
# axis sequencer and the drive-side state machine of simulated drives.
file(GLOB GEARSHIFT_CIA402_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(gearshift_cia402 STATIC ${GEARSHIFT_CIA402_SOURCES})
target_link_libraries(gearshift_cia402 PUBLIC gearshift_core)
