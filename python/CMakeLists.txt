# The Python module `gearshift` (docs/python.md): pybind11 and numpy from
# Debian, linked against the static libraries (position-independent in the
# trees that install). It lands in <build>/python, where
# `PYTHONPATH=build/python /usr/bin/python3 -c "import gearshift"` finds it,
# and `cmake --install` puts it in GEARSHIFT_PYTHON_INSTALL_DIR.
#
# The interpreter: Debian's /usr/bin/python3 unless Python_EXECUTABLE is set
# (another python3 first on the PATH, such as a pyenv shim, would give a
# module for another ABI, and it cannot see Debian's numpy).
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the module is built for")
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
find_package(pybind11 2.10 CONFIG REQUIRED)

# NO_EXTRAS: no link-time optimization or stripping (the work is in the
# static libraries, compiled as everywhere else; LTO over them doubled the
# link time).
pybind11_add_module(gearshift_python MODULE NO_EXTRAS module.cpp bind_data.cpp bind_analysis.cpp)
set_target_properties(gearshift_python PROPERTIES
  OUTPUT_NAME gearshift
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python
  # Three sources compiled side by side (pybind11's templates are most of
  # their compile time).
  UNITY_BUILD OFF)
target_link_libraries(gearshift_python PRIVATE
  gearshift_session gearshift_validation gearshift_extract gearshift_report gearshift_fit
  gearshift_io)

# Debian's python3 reads PREFIX/lib/python3.X/dist-packages for the prefix
# /usr/local (and /usr).
set(GEARSHIFT_PYTHON_INSTALL_DIR
  "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
  CACHE STRING "Where cmake --install puts the Python module, relative to the prefix")
if(GEARSHIFT_INSTALL)
  install(TARGETS gearshift_python LIBRARY DESTINATION ${GEARSHIFT_PYTHON_INSTALL_DIR}
          COMPONENT python)
endif()
