add_library(gearshift_session STATIC simulation_session.cpp stability_experiments.cpp
  recorder.cpp live_session.cpp session_tracker.cpp
  penetration_attribution.cpp
  device_session.cpp ethercat_bus_device.cpp)
target_link_libraries(gearshift_session PUBLIC gearshift_io gearshift_calibration gearshift_sim gearshift_control
  gearshift_ethercat_device
  nlohmann_json::nlohmann_json fmt::fmt)
# The version a telemetry log's provenance names (log_provenance).
target_compile_definitions(gearshift_session PRIVATE GEARSHIFT_VERSION="${PROJECT_VERSION}")
# A class holding anonymous-namespace types (live_session.cpp): compiled alone.
set_source_files_properties(live_session.cpp
                            PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
