cmake_minimum_required(VERSION 3.25)
project(armkit VERSION 0.1.0 DESCRIPTION "Motion planning and trajectory optimisation for robot arms"
        LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ARMKIT_BUILD_TESTS "Build the test suite" ON)
option(ARMKIT_BUILD_BENCH "Build the benchmarks" ON)
option(ARMKIT_BUILD_EXAMPLES "Build the examples (examples/, run by ctest -L example)" ON)
option(ARMKIT_WERROR "Treat warnings in armkit's own code as errors" ON)
option(ARMKIT_WITH_SIMAVR "Build the hardware-in-the-loop layer (firmware in simavr) when simavr is found" ON)
option(ARMKIT_BUILD_FIRMWARE "Build the Arduino Mega firmware (needs avr-g++)" ON)
option(ARMKIT_PYTHON "Build the Python module (python/) when pybind11 and Python are found" ON)
set(ARMKIT_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH
    "Shared public data (robots, problems) used by labelled tests; never copied into the project")

include(GNUInstallDirs)
set(BUILD_SHARED_LIBS ON)
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

# Third-party libraries, each wrapped by exactly one layer (see docs/STYLE.md of the project).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)
find_package(tinyxml2 REQUIRED)
find_package(console_bridge REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(NLopt REQUIRED)
find_package(fcl REQUIRED)
find_package(assimp REQUIRED)
find_package(ompl REQUIRED)

list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/cmake")
include(ArmkitLayer)
# ARMKIT_SANITIZER (asan-ubsan, tsan) and ARMKIT_FUZZ: see cmake/ArmkitSanitizers.cmake.
include(ArmkitSanitizers)

add_subdirectory(src/core)
add_subdirectory(src/io)
add_subdirectory(src/model)
add_subdirectory(src/kinematics)
add_subdirectory(src/ik)
add_subdirectory(src/trajectory)
add_subdirectory(src/plan)
add_subdirectory(src/collision)
add_subdirectory(src/planning)
add_subdirectory(src/task)
add_subdirectory(src/control)
add_subdirectory(src/sim)
add_subdirectory(src/drivers)
# armkit::hil needs simavr (libsimavr-dev, libsimavrparts1, libelf-dev); skipped without it.
if(ARMKIT_WITH_SIMAVR)
  find_package(PkgConfig QUIET)
  if(PKG_CONFIG_FOUND)
    pkg_check_modules(SIMAVR QUIET IMPORTED_TARGET simavr)
  endif()
  find_library(ARMKIT_SIMAVRPARTS_LIBRARY simavrparts)
  if(SIMAVR_FOUND AND ARMKIT_SIMAVRPARTS_LIBRARY)
    add_subdirectory(src/hil)
  else()
    message(STATUS "armkit: simavr not found (pkg-config simavr needs libelf-dev): no armkit::hil")
  endif()
endif()
# armkit::execution sits above control, sim, drivers and (when built) hil.
add_subdirectory(src/execution)
# armkit::view (a plan as an HTML page) and the page's script bundled from web/ with node.
add_subdirectory(web)
add_subdirectory(src/view)
# armkit::armkit: every layer, for programs that include <armkit/armkit.hpp>.
add_library(armkit_all INTERFACE)
add_library(armkit::armkit ALIAS armkit_all)
set_target_properties(armkit_all PROPERTIES EXPORT_NAME armkit)
target_link_libraries(armkit_all INTERFACE armkit::core armkit::model armkit::kinematics armkit::ik
  armkit::trajectory armkit::collision armkit::planning armkit::task armkit::plan armkit::control
  armkit::sim armkit::drivers armkit::execution armkit::view)
if(TARGET armkit_hil)
  target_link_libraries(armkit_all INTERFACE armkit::hil)
endif()
install(TARGETS armkit_all EXPORT armkitTargets)
# The benchmark library (bench/lib, armkit_bench) runs the CLI's benchmark commands; it alone links
# the peers (KDL), which are baselines in the benchmarks and the tests.
add_subdirectory(bench/peers)
add_subdirectory(bench/lib)
add_subdirectory(src/app)
add_subdirectory(tools/mega6gen)

if(ARMKIT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ARMKIT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(ARMKIT_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
# The Python module `armkit` (pybind11; off with a message when pybind11 or Python is missing).
if(ARMKIT_PYTHON)
  add_subdirectory(python)
endif()
if(ARMKIT_FUZZ)
  add_subdirectory(fuzz)
endif()
# After enable_testing(): the firmware directory registers the firmware.build test.
if(ARMKIT_BUILD_FIRMWARE)
  add_subdirectory(firmware)
endif()
# The HIL tests run the real firmware's ELF in simavr.
if(TARGET firmware AND TARGET armkit_hil_tests)
  add_dependencies(armkit_hil_tests firmware)
endif()

# Install and export: find_package(armkit) gives armkit::<layer> for every layer and armkit::armkit.
# The shipped robots, meshes and scenarios go to share/armkit, where an installed armkit's
# data_dir() looks (ARMKIT_DATA_DIR overrides it).
install(DIRECTORY include/armkit DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY robots meshes scenarios DESTINATION ${CMAKE_INSTALL_DATADIR}/armkit)
install(EXPORT armkitTargets NAMESPACE armkit:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/armkit)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/armkitConfig.cmake.in
  "${PROJECT_BINARY_DIR}/armkitConfig.cmake" INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/armkit)
write_basic_package_version_file("${PROJECT_BINARY_DIR}/armkitConfigVersion.cmake"
  COMPATIBILITY SameMinorVersion)
install(FILES "${PROJECT_BINARY_DIR}/armkitConfig.cmake" "${PROJECT_BINARY_DIR}/armkitConfigVersion.cmake"
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/armkit)
