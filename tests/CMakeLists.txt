include(GoogleTest)

# In the sanitizer trees the test code itself compiles at -O0, the library it
# tests keeping its -O1: the test sources were two thirds of those trees'
# compile time and -O0 nearly halves it (serve's batch: 19.7 s at -O1, 10.9 s
# at -O0; make test's CI budget), while the instrumented library under test,
# where the work is, runs as before.
function(gearshift_test_code_options target)
  if(GEARSHIFT_SANITIZE OR GEARSHIFT_SANITIZE_THREAD)
    target_compile_options(${target} PRIVATE -O0)
  endif()
endfunction()

# gearshift_test(<target> SOURCES <files...> LIBS <libs...> [WHOLE])
# Every GoogleTest test becomes a ctest test of its own (one process each),
# unless WHOLE: then the executable is one ctest test, so that a suite's
# SetUpTestSuite (an expensive shared fixture) runs once, not once per test,
# and a module of many short tests (the device-independent math) starts one
# process, not one per test: under the sanitizers a process start costs about
# 0.05 s, which 400 such tests paid in make test's 2-core budget.
function(gearshift_test target)
  cmake_parse_arguments(ARG "WHOLE" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${target} ${ARG_SOURCES})
  # One translation unit per batch of test files: GoogleTest, fmt and JSON are
  # parsed once per batch, not per file (make test builds three trees on 2 cores).
  set_target_properties(${target} PROPERTIES UNITY_BUILD ${GEARSHIFT_UNITY_BUILD}
                                             UNITY_BUILD_BATCH_SIZE 8)
  target_link_libraries(${target} PRIVATE ${ARG_LIBS} GTest::gmock GTest::gtest_main)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  gearshift_test_code_options(${target})
  if(ARG_WHOLE)
    add_test(NAME ${target} COMMAND ${target})
    # Long: start it first, beside the many short ones.
    set_tests_properties(${target} PROPERTIES
      ENVIRONMENT "GEARSHIFT_SOURCE_DIR=${PROJECT_SOURCE_DIR}" COST 10000)
  else()
    gtest_discover_tests(${target} DISCOVERY_TIMEOUT 120
      PROPERTIES ENVIRONMENT "GEARSHIFT_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  endif()
endfunction()

# The modules that start no thread and share nothing between threads (no
# std::thread, std::async or atomics in their sources) have nothing for
# ThreadSanitizer to find: their tests run in the release and the ASan+UBSan
# trees, not in the TSan tree, where they were half of its time (make test's
# CI budget). The modules with threads are tested in all three. `report`
# reads a stop flag that a signal handler sets, and starts no thread either.
# `validation` replays on the simulation session, which starts no thread.
# The TSan test preset (CMakePresets.json) leaves out, for the same reason,
# the tests of commands that start no thread in modules that do: the CLI's
# extract, validate and stability commands, and its simulations without a
# log (every gear with every grip, the co-contracted grip, the telemetry
# count without a log), whose one thread is the simulation's; nor, for the
# same reason, the single-threaded experiments of modules that have threads:
# the per-gear and lane-sweep rendering accuracy of the shipped boxes, the
# passivity walls and wall contacts (their logger hand-off is the same code
# path as CsvTelemetryLoggerTest's, the SIGINT tests' and RandomContacts',
# which stay), the gearbox loaders' and value ranges' parsers, the recorder,
# the per-gear damping identification, the CLI's input bounds, --help walk
# and stops of extract/validate/record, and the calibration commands.
if(NOT GEARSHIFT_SANITIZE_THREAD)
  add_subdirectory(report)
  add_subdirectory(kinematics)
  add_subdirectory(estimation)
  add_subdirectory(stability)
  add_subdirectory(render)
  add_subdirectory(gearbox)
  add_subdirectory(sim)
  add_subdirectory(fit)
  add_subdirectory(physics)
  add_subdirectory(extract)
  add_subdirectory(validation)
  add_subdirectory(cia402)
  add_subdirectory(akd)
  add_subdirectory(rig)
  add_subdirectory(calibration)
endif()
add_subdirectory(core)
add_subdirectory(ethercat)
add_subdirectory(ethercat_master)
add_subdirectory(ethercat_sim)
add_subdirectory(ethercat_device)
add_subdirectory(io)
add_subdirectory(control)
add_subdirectory(realtime)
add_subdirectory(app)
add_subdirectory(session)
add_subdirectory(serve)
add_subdirectory(browser)
