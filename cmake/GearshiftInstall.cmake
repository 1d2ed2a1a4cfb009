# Install rules: headers under include/gearshift/, the static libraries, the
# CLI, a CMake package (find_package(gearshift) gives gearshift::gearshift and
# gearshift::<module>) and a pkg-config file (gearshift.pc). docs/embedding.md
# shows a consumer of each.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(GEARSHIFT_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/gearshift)

install(DIRECTORY ${PROJECT_SOURCE_DIR}/src/gearshift/
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/gearshift
  FILES_MATCHING PATTERN "*.hpp"
  PATTERN "python" EXCLUDE)

set(GEARSHIFT_LIBRARY_TARGETS gearshift_all)
foreach(module IN LISTS GEARSHIFT_MODULES)
  list(APPEND GEARSHIFT_LIBRARY_TARGETS gearshift_${module})
endforeach()
install(TARGETS ${GEARSHIFT_LIBRARY_TARGETS} EXPORT gearshiftTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
if(TARGET gearshift)
  install(TARGETS gearshift RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

install(EXPORT gearshiftTargets NAMESPACE gearshift:: DESTINATION ${GEARSHIFT_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/gearshiftConfig.cmake.in
  ${PROJECT_BINARY_DIR}/gearshiftConfig.cmake INSTALL_DESTINATION ${GEARSHIFT_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/gearshiftConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/gearshiftConfig.cmake
              ${PROJECT_BINARY_DIR}/gearshiftConfigVersion.cmake
        DESTINATION ${GEARSHIFT_CMAKE_DIR})

# pkg-config: the static libraries from the top of the dependency graph down
# (a static link resolves left to right), then what they need.
set(GEARSHIFT_PC_LIBS "")
set(GEARSHIFT_LINK_ORDER report serve rig validation extract session calibration ethercat_device io fit
    physics control stability render gearbox estimation sim device kinematics ethercat_sim
    ethercat_master realtime ethercat cia402 akd)
foreach(module IN LISTS GEARSHIFT_LINK_ORDER)
  string(APPEND GEARSHIFT_PC_LIBS " -lgearshift_${module}")
endforeach()
# The prefix relative to the .pc file's directory: the install tree can move.
file(RELATIVE_PATH GEARSHIFT_PC_PREFIX /prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig /prefix)
configure_file(${PROJECT_SOURCE_DIR}/cmake/gearshift.pc.in ${PROJECT_BINARY_DIR}/gearshift.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/gearshift.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
