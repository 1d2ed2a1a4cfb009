add_library(gearshift_gearbox STATIC
  curve.cpp
  gearbox_profile.cpp
  state_machines.cpp
  sync_release.cpp)
target_link_libraries(gearshift_gearbox PUBLIC gearshift_core)
