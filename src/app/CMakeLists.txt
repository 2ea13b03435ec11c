# The CLI parses options, calls the libraries and prints; the benchmark commands run armkit_bench.
add_executable(armkit main.cpp robot_cli.cpp traj_cli.cpp ik_cli.cpp plan_cli.cpp task_cli.cpp
  control_cli.cpp control_bench_cli.cpp firmware_cli.cpp view_cli.cpp soak_cli.cpp)
find_package(Threads REQUIRED)
target_link_libraries(armkit PRIVATE Threads::Threads armkit::kinematics armkit::ik armkit::trajectory armkit::planning armkit::task armkit::plan armkit::execution armkit::sim armkit::drivers armkit::view armkit_bench CLI11::CLI11 armkit_io)
armkit_warnings(armkit)
install(TARGETS armkit RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
target_compile_definitions(armkit PRIVATE ARMKIT_BUILD_DIR="${CMAKE_BINARY_DIR}")
if(TARGET armkit_hil)
  target_sources(armkit PRIVATE link_cli.cpp)
  target_link_libraries(armkit PRIVATE armkit::hil)
  target_compile_definitions(armkit PRIVATE ARMKIT_WITH_HIL)
endif()
