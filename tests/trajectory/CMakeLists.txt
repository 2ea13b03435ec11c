# Trajectory tests (issue 5).
armkit_test(armkit_trajectory_tests
  SOURCES trajectory_test.cpp
  LABELS unit
  LIBS armkit::trajectory nlohmann_json::nlohmann_json)
target_include_directories(armkit_trajectory_tests PRIVATE ${PROJECT_SOURCE_DIR}/src/trajectory)

# Smoke run of the benchmark: exits 0 and writes JSON with an "armkit" row.
add_test(NAME bench.traj_smoke
  COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit> -DOUT=${CMAKE_CURRENT_BINARY_DIR}/traj_smoke.json
          -P ${CMAKE_CURRENT_SOURCE_DIR}/traj_smoke.cmake)
set_tests_properties(bench.traj_smoke PROPERTIES LABELS bench TIMEOUT 120)
