# The EtherCAT master: bring-up (scan, SII, AL states), the mailbox and CoE
# SDO client, the process image (PDO mapping, SyncManagers, FMMUs),
# distributed clocks, the cyclic exchange with its diagnostics and bus-fault
# supervision, and the cycle thread. Built on the wire (src/gearshift/ethercat).
file(GLOB GEARSHIFT_ETHERCAT_MASTER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(gearshift_ethercat_master STATIC ${GEARSHIFT_ETHERCAT_MASTER_SOURCES})
target_link_libraries(gearshift_ethercat_master PUBLIC gearshift_ethercat gearshift_realtime fmt::fmt
  Threads::Threads)
