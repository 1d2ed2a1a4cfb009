# The EtherCAT device backend: two Kollmorgen AKD drives in CiA 402 cyclic
# synchronous torque behind device::Device, configured from a lever preset.
file(GLOB GEARSHIFT_ETHERCAT_DEVICE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(gearshift_ethercat_device STATIC ${GEARSHIFT_ETHERCAT_DEVICE_SOURCES})
target_link_libraries(gearshift_ethercat_device PUBLIC gearshift_ethercat_master gearshift_cia402
  gearshift_akd gearshift_device gearshift_sim fmt::fmt Threads::Threads)
