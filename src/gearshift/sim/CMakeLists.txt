add_library(gearshift_sim STATIC
  lever_model.cpp
  simulated_lever.cpp
  hand.cpp
  shift_pattern.cpp
  maneuver.cpp
  simulated_operator.cpp)
target_link_libraries(gearshift_sim PUBLIC gearshift_device gearshift_kinematics)
