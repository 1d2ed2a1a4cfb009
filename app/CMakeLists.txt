add_executable(gearshift main.cpp simulate_command.cpp device_command.cpp gearbox_command.cpp
  stability_command.cpp record_command.cpp fit_command.cpp extract_command.cpp validate_command.cpp
  latency_command.cpp serve_command.cpp report_command.cpp ethercat_command.cpp rig_command.cpp
  run_command.cpp calibrate_command.cpp)
target_link_libraries(gearshift PRIVATE gearshift_rig gearshift_ethercat_master gearshift_ethercat_sim gearshift_cia402 gearshift_serve gearshift_report gearshift_validation gearshift_session gearshift_calibration gearshift_extract gearshift_fit CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)
# CLI11 2.1 is header-only and takes ~10-17 s to compile per file (more under
# the sanitizers): the commands compile as one translation unit. clang-tidy
# still lints each file (it infers their flags from this target's).
# The version a calibration file names (calibrate_command.cpp); main.cpp
# has it from the report library.
set_target_properties(gearshift PROPERTIES UNITY_BUILD ${GEARSHIFT_UNITY_BUILD}
                                           UNITY_BUILD_BATCH_SIZE 16)
