# One library per concern; dependencies point down:
#   core <- kinematics <- device <- sim
#   core <- gearbox <- render <- stability;  core <- estimation
#   device, render, stability, estimation <- control
#   sim, control <- io <- session <- app (CLI)
#   core <- fit;  core <- physics (the lumped gearbox model behind the recorder)
#   fit, io <- extract <- app
add_library(gearshift_core INTERFACE)
target_link_libraries(gearshift_core INTERFACE gearshift_options)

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
  stability/method_factory.cpp)
target_link_libraries(gearshift_stability PUBLIC gearshift_render)

# New modules list their sources by glob so a file added there builds at once.
file(GLOB GEARSHIFT_FIT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fit/*.cpp)
add_library(gearshift_fit STATIC ${GEARSHIFT_FIT_SOURCES})
target_link_libraries(gearshift_fit PUBLIC gearshift_core gearshift_gearbox fmt::fmt)

file(GLOB GEARSHIFT_PHYSICS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/physics/*.cpp)
add_library(gearshift_physics STATIC ${GEARSHIFT_PHYSICS_SOURCES})
target_link_libraries(gearshift_physics PUBLIC gearshift_core)

add_subdirectory(sim)
add_subdirectory(control)
add_subdirectory(io)
add_subdirectory(session)

file(GLOB GEARSHIFT_EXTRACT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/extract/*.cpp)
add_library(gearshift_extract STATIC ${GEARSHIFT_EXTRACT_SOURCES})
target_link_libraries(gearshift_extract PUBLIC gearshift_fit gearshift_io gearshift_session fmt::fmt)
