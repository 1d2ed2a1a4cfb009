# Device presets, gearbox profiles and gearbox models are compiled into the binary, so
# `gearshift` runs from any directory; editing one re-embeds it on the next build.
file(GLOB GEARSHIFT_DEVICE_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/data/devices/*.toml)
file(GLOB GEARSHIFT_GEARBOX_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/data/gearboxes/*.toml)
file(GLOB GEARSHIFT_MODEL_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/data/models/*.toml)
set(GEARSHIFT_EMBEDDED_PRESETS_CPP ${CMAKE_CURRENT_BINARY_DIR}/embedded_presets.cpp)
# A ';' would split the command line; the script splits on '|'.
string(REPLACE ";" "|" GEARSHIFT_DEVICE_LIST "${GEARSHIFT_DEVICE_FILES}")
string(REPLACE ";" "|" GEARSHIFT_GEARBOX_LIST "${GEARSHIFT_GEARBOX_FILES}")
string(REPLACE ";" "|" GEARSHIFT_MODEL_LIST "${GEARSHIFT_MODEL_FILES}")
add_custom_command(
  OUTPUT ${GEARSHIFT_EMBEDDED_PRESETS_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${GEARSHIFT_EMBEDDED_PRESETS_CPP}
          "-DDEVICES=${GEARSHIFT_DEVICE_LIST}" "-DGEARBOXES=${GEARSHIFT_GEARBOX_LIST}"
          "-DMODELS=${GEARSHIFT_MODEL_LIST}"
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_presets.cmake
  DEPENDS ${GEARSHIFT_DEVICE_FILES} ${GEARSHIFT_GEARBOX_FILES} ${GEARSHIFT_MODEL_FILES}
          ${PROJECT_SOURCE_DIR}/cmake/embed_presets.cmake
  COMMENT "Embedding device presets and gearbox profiles"
  VERBATIM)

add_library(gearshift_io STATIC
  device_preset.cpp
  gearbox_loader.cpp
  gearbox_choices.cpp
  csv_logger.cpp
  csv_table.cpp
  recording.cpp
  gearbox_writer.cpp
  gearbox_model_loader.cpp
  fault_dump.cpp
  input_file.cpp
  command_files.cpp
  partial_file.cpp
  ${GEARSHIFT_EMBEDDED_PRESETS_CPP})
target_link_libraries(gearshift_io PUBLIC
  gearshift_sim gearshift_control gearshift_gearbox gearshift_physics tomlplusplus::tomlplusplus fmt::fmt Threads::Threads)
# File-local names that clash with a neighbour's in a unity batch.
set_source_files_properties(gearbox_model_loader.cpp gearbox_writer.cpp gearbox_loader.cpp
                            PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
# Generated at build time: out of the batches, so that clang-tidy can lint a
# tree that is only configured.
set_source_files_properties(${GEARSHIFT_EMBEDDED_PRESETS_CPP} PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
