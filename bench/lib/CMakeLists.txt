# armkit_bench: the benchmarks as functions (settings in, results out) and their JSON, CSV, log,
# table and plot writers, for the `armkit` CLI's benchmark commands and the bench executables;
# ik_plugin.cpp loads IK solver plugins (include/armkit/ik/plugin.h) with dlopen.
find_package(Threads REQUIRED)
add_library(armkit_bench STATIC plan_bench.cpp collision_bench.cpp ik_bench.cpp ik_plugin.cpp
  ik_tracking.cpp ik_completeness.cpp ik_scene.cpp traj_bench.cpp control_bench.cpp control_bench_report.cpp
  control_bench_figures.cpp control_bench_hil.cpp control_metrics.cpp merge.cpp ompl_log.cpp)
target_include_directories(armkit_bench PUBLIC ${PROJECT_SOURCE_DIR}/bench/include)
target_link_libraries(armkit_bench
  PUBLIC armkit::planning armkit::trajectory armkit::task armkit::plan armkit::control armkit::sim
  PRIVATE armkit::ik armkit::execution armkit_kdl_peer armkit_io Threads::Threads ${CMAKE_DL_LIBS})
set_target_properties(armkit_bench PROPERTIES POSITION_INDEPENDENT_CODE ON)
armkit_warnings(armkit_bench)
# link-bench needs the firmware in the emulator (armkit::hil).
if(TARGET armkit_hil)
  target_sources(armkit_bench PRIVATE link_bench.cpp)
  target_link_libraries(armkit_bench PUBLIC armkit::hil PRIVATE armkit::drivers)
  target_compile_definitions(armkit_bench PRIVATE ARMKIT_BENCH_WITH_HIL)
endif()
