add_executable(gearshift main.cpp simulate_command.cpp device_command.cpp gearbox_command.cpp
  stability_command.cpp record_command.cpp fit_command.cpp extract_command.cpp validate_command.cpp
  latency_command.cpp)
target_link_libraries(gearshift PRIVATE gearshift_session gearshift_extract gearshift_fit CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)
