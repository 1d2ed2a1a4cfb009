cmake_minimum_required(VERSION 3.25)
project(gearshift VERSION 0.1.0 DESCRIPTION "Real-time haptic gearshift control" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# Static libraries that a consumer may link into a shared object (the Python
# module, a plugin): position-independent code, in the trees that install.
# The sanitizer trees keep the compiler's default (PIE): their wall-clock
# session tests run close to their deadlines on 2 cores.
if(NOT GEARSHIFT_SANITIZE AND NOT GEARSHIFT_SANITIZE_THREAD)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON CACHE BOOL "Build position-independent code")
endif()

# As a subproject (add_subdirectory, FetchContent) gearshift builds its
# libraries only, with its warnings and -Werror on its own targets alone
# (gearshift_options is linked PRIVATE to each, at the end of this file) and
# no variable of the parent's touched.
option(GEARSHIFT_WERROR "Treat compiler warnings as errors (gearshift's own targets)" ${PROJECT_IS_TOP_LEVEL})
option(GEARSHIFT_BUILD_CLI "Build the gearshift command-line program" ${PROJECT_IS_TOP_LEVEL})
option(GEARSHIFT_INSTALL "Generate the install rules (headers, libraries, CMake package, pkg-config)" ${PROJECT_IS_TOP_LEVEL})
option(GEARSHIFT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# ThreadSanitizer cannot be combined with AddressSanitizer, hence its own option and build tree.
option(GEARSHIFT_SANITIZE_THREAD "Build with ThreadSanitizer" OFF)
option(GEARSHIFT_BUILD_TESTS "Build the test suite" ${PROJECT_IS_TOP_LEVEL})
# The test executables and the CLI compile their sources in batches (CMake's
# unity build): GoogleTest and CLI11 are parsed once per batch (make test
# builds three trees on 2 cores). clang-tidy still lints every file of the CLI
# (it infers a file's flags from its target's unity source); the library is
# not batched.
option(GEARSHIFT_UNITY_BUILD "Batch the CLI's and the tests' sources into fewer translation units" ON)
option(GEARSHIFT_BUILD_BENCH "Build the benchmarks" ${PROJECT_IS_TOP_LEVEL})
# The Python module (python/, docs/python.md): needs pybind11-dev and
# python3-dev (scripts/install-deps.sh). Not in the sanitizer trees: a module
# loaded by an uninstrumented python3 cannot carry ASan or TSan.
if(PROJECT_IS_TOP_LEVEL AND NOT GEARSHIFT_SANITIZE AND NOT GEARSHIFT_SANITIZE_THREAD)
  set(GEARSHIFT_PYTHON_DEFAULT ON)
else()
  set(GEARSHIFT_PYTHON_DEFAULT OFF)
endif()
option(GEARSHIFT_BUILD_PYTHON "Build the Python module" ${GEARSHIFT_PYTHON_DEFAULT})

find_package(Threads REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json REQUIRED)
# Header-only, used inside the calibration module's sources only.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# The build flags of gearshift's own targets: never a usage requirement of a
# library (a consumer keeps its own warnings and optimization flags).
add_library(gearshift_options INTERFACE)
target_compile_options(gearshift_options INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Woverloaded-virtual
  -Wold-style-cast -Wimplicit-fallthrough
  # -fPIC would otherwise keep GCC from inlining a function another object
  # could interpose; nothing in gearshift is meant to be interposed.
  -fno-semantic-interposition
  # -O2 after CMake's Release -O3 (the last -O wins): GCC 12's -O3 raises false
  # -Wrestrict warnings inside libstdc++'s std::string (GCC PR 105329) that
  # -Werror turns into build failures; the simulation meets its speed goal at -O2.
  $<$<CONFIG:Release>:-O2>)
if(GEARSHIFT_WERROR)
  target_compile_options(gearshift_options INTERFACE -Werror)
endif()
if(GEARSHIFT_SANITIZE)
  # UBSan without the checks AddressSanitizer already makes or that do not apply here, which
  # were a third of this tree's compile time (the CI budget): null (ASan reports a null
  # dereference as a SEGV with its stack), object-size (ASan's bounds), alignment (no packed
  # or reinterpreted data), vptr (no downcasts), the nonnull attributes. Signed overflow,
  # shifts, array bounds, float-to-int casts of NaN or inf, bool/enum loads, pointer
  # overflow, division by zero and missing returns are all still checked.
  set(GEARSHIFT_UBSAN_SKIPPED
      null,alignment,object-size,vptr,nonnull-attribute,returns-nonnull-attribute)
  target_compile_options(gearshift_options INTERFACE
    -fsanitize=address,undefined -fno-sanitize=${GEARSHIFT_UBSAN_SKIPPED}
    -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(gearshift_options INTERFACE -fsanitize=address,undefined
    -fno-sanitize=${GEARSHIFT_UBSAN_SKIPPED})
endif()
if(GEARSHIFT_SANITIZE_THREAD)
  if(GEARSHIFT_SANITIZE)
    message(FATAL_ERROR "GEARSHIFT_SANITIZE_THREAD and GEARSHIFT_SANITIZE exclude each other: "
                        "ThreadSanitizer cannot run with AddressSanitizer; use two build trees")
  endif()
  # -Wno-maybe-uninitialized: at -O1 with TSan's instrumentation GCC 12 raises false
  # "may be used uninitialized" warnings on the payload of an empty std::optional
  # (GCC PR 80635, src/gearshift/session/ripple_identification.cpp); the release and ASan builds
  # still enforce the warning with -Werror.
  target_compile_options(gearshift_options INTERFACE
    -fsanitize=thread -fno-omit-frame-pointer -Wno-maybe-uninitialized)
  target_link_options(gearshift_options INTERFACE -fsanitize=thread)
endif()

# The libraries compile in unity batches too: make test compiles src/ in three
# trees (optimized, ASan+UBSan, TSan) on 2 cores, and every source parses the
# same standard, fmt, JSON and TOML headers; clang-tidy lints the batches.
if(GEARSHIFT_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE 8)
endif()

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(EmbedFiles)

add_subdirectory(src/gearshift)
if(GEARSHIFT_BUILD_CLI)
  add_subdirectory(app)
endif()
if(GEARSHIFT_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(GEARSHIFT_BUILD_TESTS AND NOT GEARSHIFT_BUILD_CLI)
  message(FATAL_ERROR "GEARSHIFT_BUILD_TESTS needs GEARSHIFT_BUILD_CLI: the tests run the CLI")
endif()
if(GEARSHIFT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

if(GEARSHIFT_BUILD_BENCH AND NOT GEARSHIFT_SANITIZE AND NOT GEARSHIFT_SANITIZE_THREAD)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# Every target gearshift defines (libraries, the CLI, tests, benchmarks) is
# built with gearshift_options, privately: BUILD_INTERFACE keeps it out of the
# installed package, and a PRIVATE link of a static library carries only its
# link options (the sanitizers') to what links it.
function(gearshift_own_targets out_var dir)
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(sub IN LISTS subdirs)
    gearshift_own_targets(sub_targets ${sub})
    list(APPEND targets ${sub_targets})
  endforeach()
  set(${out_var} ${targets} PARENT_SCOPE)
endfunction()
gearshift_own_targets(GEARSHIFT_TARGETS ${PROJECT_SOURCE_DIR})
foreach(target IN LISTS GEARSHIFT_TARGETS)
  get_target_property(type ${target} TYPE)
  if(type MATCHES "^(STATIC_LIBRARY|SHARED_LIBRARY|MODULE_LIBRARY|EXECUTABLE)$")
    target_link_libraries(${target} PRIVATE $<BUILD_INTERFACE:gearshift_options>)
  endif()
endforeach()

if(GEARSHIFT_INSTALL)
  include(GearshiftInstall)
endif()
