# The simulated EtherCAT slaves: a chain of slave controllers (registers,
# SyncManagers, FMMUs, DC, SII EEPROM), each with an object dictionary, a
# CoE SDO server and a small application; fault injection; a runner that
# serves a chain on any transport.
file(GLOB GEARSHIFT_ETHERCAT_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(gearshift_ethercat_sim STATIC ${GEARSHIFT_ETHERCAT_SIM_SOURCES})
target_link_libraries(gearshift_ethercat_sim PUBLIC gearshift_ethercat)
