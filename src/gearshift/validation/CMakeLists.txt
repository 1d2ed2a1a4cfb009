# Validation: a recording replayed on a rendered profile (through the
# simulation session's closed loop), compared with the recorded force, and
# the shift-quality metrics of both (docs/validation.md).
add_library(gearshift_validation STATIC replay.cpp shift_quality.cpp)
target_link_libraries(gearshift_validation PUBLIC gearshift_session gearshift_io
  nlohmann_json::nlohmann_json fmt::fmt)
# File-local names that clash with each other's in a unity batch: compiled alone.
set_source_files_properties(replay.cpp shift_quality.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
