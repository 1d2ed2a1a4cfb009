# Calibration and characterization procedures on a device (docs/calibration.md):
# each runs its own loop through device::Device on a Bench; the calibration
# file they write is what sessions load (--calibration).
file(GLOB GEARSHIFT_CALIBRATION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(gearshift_calibration STATIC ${GEARSHIFT_CALIBRATION_SOURCES})
target_link_libraries(gearshift_calibration PUBLIC gearshift_io gearshift_sim gearshift_control
  tomlplusplus::tomlplusplus fmt::fmt)
# Eigen is header-only and in no public header: an installed gearshift does
# not need it.
target_link_libraries(gearshift_calibration PRIVATE $<BUILD_INTERFACE:Eigen3::Eigen>)
# One batch: its headers (sim, control, io, fmt, toml++) are parsed once.
set_target_properties(gearshift_calibration PROPERTIES UNITY_BUILD_BATCH_SIZE 16)
