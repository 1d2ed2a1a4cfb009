# The Kollmorgen AKD on EtherCAT: identity, objects, PDO mapping, 0x60C2
# encoding, unit conversions and fault texts, for both ends of the wire.
file(GLOB GEARSHIFT_AKD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(gearshift_akd STATIC ${GEARSHIFT_AKD_SOURCES})
target_link_libraries(gearshift_akd PUBLIC gearshift_core)
