add_library(gearshift_control STATIC
  fault.cpp
  safety_envelope.cpp
  control_loop.cpp
  clock.cpp
  drivers.cpp
  timing_stats.cpp
  stop_signal.cpp
  ripple_compensation.cpp)
target_link_libraries(gearshift_control PUBLIC
  gearshift_device gearshift_render gearshift_stability gearshift_estimation gearshift_realtime
  Threads::Threads)
