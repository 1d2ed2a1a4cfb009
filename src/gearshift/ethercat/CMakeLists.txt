# The EtherCAT wire: frame codec, registers, SII and mailbox formats, the
# transports (raw socket, in process) and pcap capture. The master
# (src/gearshift/ethercat_master) and the simulated slaves (src/gearshift/ethercat_sim) build on it.
file(GLOB GEARSHIFT_ETHERCAT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(gearshift_ethercat STATIC ${GEARSHIFT_ETHERCAT_SOURCES})
target_link_libraries(gearshift_ethercat PUBLIC gearshift_core fmt::fmt)
