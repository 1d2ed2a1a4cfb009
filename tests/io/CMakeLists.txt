gearshift_test(gearshift_io_tests
  SOURCES
    device_preset_test.cpp
    csv_logger_test.cpp
    preset_plant_test.cpp
    gearbox_loader_test.cpp
    gearbox_choices_test.cpp
    recording_test.cpp
    gearbox_writer_test.cpp
    value_ranges_test.cpp
    input_file_test.cpp
    command_files_test.cpp
    partial_file_test.cpp
  LIBS gearshift_io)
