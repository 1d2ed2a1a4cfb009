# One library per concern; dependencies point down:
#   core <- kinematics <- device <- sim
#   core <- gearbox <- render <- stability;  core <- estimation
#   device, render, stability, estimation <- control
#   sim, control <- io <- calibration (procedures on a device) <- session <- app (CLI)
#   core <- fit;  core <- physics (the lumped gearbox model behind the recorder)
#   fit, io <- extract <- app
#   core <- realtime <- control;  core <- ethercat (wire) <- ethercat_sim
#   ethercat, realtime <- ethercat_master;  ethercat_master, ethercat_sim <- app
#   core <- cia402 (CiA 402 drives) <- app;  akd (the Kollmorgen AKD's profile, no dependencies)
#   ethercat_master, cia402, akd, device, sim <- ethercat_device (the lever on two AKDs)
#   ethercat_sim, cia402, akd, sim, session <- rig (the simulated rig) <- app
#   session <- validation (replay and shift-quality metrics) <- app
#   session <- serve (the dashboard's HTTP server) <- app;  validation, extract <- report <- app
# Headers are included as "gearshift/<module>/<name>.hpp", from src/ here and
# from include/ when installed (cmake/GearshiftInstall.cmake).
add_library(gearshift_core INTERFACE)
target_include_directories(gearshift_core INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src> $<INSTALL_INTERFACE:include>)
target_compile_features(gearshift_core INTERFACE cxx_std_20)

add_library(gearshift_kinematics STATIC kinematics/spherical_lever.cpp)
target_link_libraries(gearshift_kinematics PUBLIC gearshift_core)

add_library(gearshift_device STATIC device/device.cpp device/fault_injector.cpp)
target_link_libraries(gearshift_device PUBLIC gearshift_kinematics)

add_library(gearshift_estimation STATIC
  estimation/anti_spike.cpp
  estimation/foaw.cpp
  estimation/estimator_factory.cpp)
target_link_libraries(gearshift_estimation PUBLIC gearshift_core)

add_subdirectory(gearbox)

add_library(gearshift_render STATIC render/spring_wall_renderer.cpp render/gearbox_renderer.cpp)
target_link_libraries(gearshift_render PUBLIC gearshift_core gearshift_gearbox)

add_library(gearshift_stability STATIC
  stability/passivity_check.cpp
  stability/port_energy.cpp
  stability/tdpa.cpp
  stability/mbpa.cpp
  stability/adaptive_damping.cpp
  stability/stability_filter.cpp
  stability/method_factory.cpp
  stability/damping_identification.cpp)
target_link_libraries(gearshift_stability PUBLIC gearshift_render)

# New modules list their sources by glob so a file added there builds at once.
file(GLOB GEARSHIFT_FIT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fit/*.cpp)
add_library(gearshift_fit STATIC ${GEARSHIFT_FIT_SOURCES})
target_link_libraries(gearshift_fit PUBLIC gearshift_core gearshift_gearbox fmt::fmt)

file(GLOB GEARSHIFT_PHYSICS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/physics/*.cpp)
add_library(gearshift_physics STATIC ${GEARSHIFT_PHYSICS_SOURCES})
target_link_libraries(gearshift_physics PUBLIC gearshift_core)

# A cycle thread made real-time (SCHED_FIFO, locked memory, CPU affinity):
# the control loop's and the EtherCAT bus cycle's.
add_library(gearshift_realtime STATIC realtime/realtime_thread.cpp)
target_link_libraries(gearshift_realtime PUBLIC gearshift_core Threads::Threads)

add_subdirectory(sim)
add_subdirectory(control)
add_subdirectory(io)
add_subdirectory(calibration)
add_subdirectory(session)
add_subdirectory(validation)
add_subdirectory(ethercat)
add_subdirectory(ethercat_master)
add_subdirectory(ethercat_sim)
add_subdirectory(cia402)
add_subdirectory(akd)
add_subdirectory(ethercat_device)
add_subdirectory(rig)

file(GLOB GEARSHIFT_EXTRACT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/extract/*.cpp)
add_library(gearshift_extract STATIC ${GEARSHIFT_EXTRACT_SOURCES})
target_link_libraries(gearshift_extract PUBLIC gearshift_fit gearshift_io gearshift_stability fmt::fmt
  nlohmann_json::nlohmann_json)

# The dashboard: its own HTTP server (serve/http_server.hpp) and the page it
# serves, embedded from web/dashboard/.
file(GLOB GEARSHIFT_WEB_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/web/dashboard/*)
gearshift_embed_files(GEARSHIFT_WEB_ASSETS_CPP HEADER gearshift/serve/web_assets.hpp
  NAMESPACE gearshift::serve FUNCTION web_assets BASE ${PROJECT_SOURCE_DIR}/web/dashboard
  FILES ${GEARSHIFT_WEB_FILES})
file(GLOB GEARSHIFT_SERVE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/serve/*.cpp)
add_library(gearshift_serve STATIC ${GEARSHIFT_SERVE_SOURCES} ${GEARSHIFT_WEB_ASSETS_CPP})
target_link_libraries(gearshift_serve PUBLIC gearshift_session
  nlohmann_json::nlohmann_json fmt::fmt Threads::Threads)

# Reports: the figures' data computed here, the plots drawn by Debian's
# matplotlib from a script embedded from src/gearshift/report/python/.
file(GLOB GEARSHIFT_REPORT_SCRIPTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/report/python/*.py)
gearshift_embed_files(GEARSHIFT_REPORT_SCRIPTS_CPP HEADER gearshift/report/report_scripts.hpp
  NAMESPACE gearshift::report FUNCTION report_scripts BASE ${CMAKE_CURRENT_SOURCE_DIR}/report/python
  FILES ${GEARSHIFT_REPORT_SCRIPTS})
file(GLOB GEARSHIFT_REPORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/report/*.cpp)
add_library(gearshift_report STATIC ${GEARSHIFT_REPORT_SOURCES} ${GEARSHIFT_REPORT_SCRIPTS_CPP})
target_link_libraries(gearshift_report PUBLIC gearshift_validation gearshift_extract
  nlohmann_json::nlohmann_json fmt::fmt)
target_compile_definitions(gearshift_report PUBLIC GEARSHIFT_VERSION="${PROJECT_VERSION}")

# gearshift::gearshift: every module (an embedding program links this), and
# gearshift::<module> for one module and what it needs. Also the names of the
# installed package's targets (cmake/GearshiftInstall.cmake).
set(GEARSHIFT_MODULES core kinematics device estimation gearbox render stability fit physics
    realtime sim control io calibration session validation ethercat ethercat_master ethercat_sim cia402 akd
    ethercat_device rig extract serve report)
set(GEARSHIFT_MODULES ${GEARSHIFT_MODULES} PARENT_SCOPE)
add_library(gearshift_all INTERFACE)
set_target_properties(gearshift_all PROPERTIES EXPORT_NAME gearshift)
add_library(gearshift::gearshift ALIAS gearshift_all)
foreach(module IN LISTS GEARSHIFT_MODULES)
  set_target_properties(gearshift_${module} PROPERTIES EXPORT_NAME ${module})
  add_library(gearshift::${module} ALIAS gearshift_${module})
  target_link_libraries(gearshift_all INTERFACE gearshift_${module})
endforeach()
