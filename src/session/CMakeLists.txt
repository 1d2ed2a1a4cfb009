add_library(gearshift_session STATIC simulation_session.cpp stability_experiments.cpp
  ripple_identification.cpp
  recorder.cpp replay.cpp shift_quality.cpp live_session.cpp)
target_link_libraries(gearshift_session PUBLIC gearshift_io gearshift_sim gearshift_control
  nlohmann_json::nlohmann_json fmt::fmt)
