find_package(GTest REQUIRED)
include(GoogleTest)

# armkit_test(NAME SOURCES ... LABELS ... [LIBS ...]): one GoogleTest binary; tests that print
# "skipped: <path> not found" (GTEST_SKIP) are reported by CTest as skipped.
function(armkit_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LABELS;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE GTest::gtest_main ${ARG_LIBS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    ARMKIT_TEST_SHARED_DIR="${ARMKIT_SHARED_DIR}" ARMKIT_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  armkit_warnings(${name})
  # gtest_discover_tests flattens its PROPERTIES into one list, so LABELS "a;b" would eat the
  # properties after it: pass the first label there and set the full list afterwards on the
  # discovered tests (<name>_TESTS, in the same CTest scope).
  list(GET ARG_LABELS 0 first_label)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS "${first_label}" SKIP_REGULAR_EXPRESSION "skipped:"
               ENVIRONMENT "ARMKIT_SHARED_DIR=${ARMKIT_SHARED_DIR}")
  list(LENGTH ARG_LABELS n_labels)
  if(n_labels GREATER 1)
    set(labels "${ARG_LABELS}")
    set(labels_file "${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake")
    file(CONFIGURE OUTPUT "${labels_file}" @ONLY CONTENT
      "foreach(t IN LISTS ${name}_TESTS)\n  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"@labels@\")\nendforeach()\n")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${labels_file}")
  endif()
endfunction()

armkit_test(armkit_unit_tests
  SOURCES unit/model_builder_test.cpp unit/urdf_diagnostics_test.cpp unit/dh_test.cpp
          unit/kinematics_test.cpp unit/statics_test.cpp unit/no_alloc_test.cpp
          unit/sincos_test.cpp unit/moveit_io_test.cpp
          unit/enum_names_test.cpp
  LABELS unit
  LIBS armkit::kinematics armkit::control)

# The control layer's header-only core (PID, fixed point): no layer library needed.
armkit_test(armkit_control_core_tests
  SOURCES control/pid_test.cpp control/fixed_narrow_test.cpp
  LABELS unit
  LIBS armkit::core)
# The same suite with Fixed's 32-bit arithmetic (the AVR default) forced on for the host.
armkit_test(armkit_control_narrow_tests
  SOURCES control/pid_test.cpp control/fixed_narrow_test.cpp
  LABELS unit
  LIBS armkit::core)
target_compile_definitions(armkit_control_narrow_tests PRIVATE ARMKIT_FIXED_NARROW_ARITHMETIC=1)

# The same PID header builds for an ATmega2560 as C++14 with avr-libc only (no C++ library).
find_program(ARMKIT_AVR_GXX avr-g++)
if(ARMKIT_AVR_GXX)
  add_test(NAME firmware.pid_avr_build
    COMMAND ${ARMKIT_AVR_GXX} -mmcu=atmega2560 -std=gnu++14 -Os -Wall -Wextra -Wpedantic -Wshadow
            -Wold-style-cast -Werror -I${PROJECT_SOURCE_DIR}/include
            ${CMAKE_CURRENT_SOURCE_DIR}/control/pid_avr_check.cpp
            -o ${CMAKE_CURRENT_BINARY_DIR}/pid_avr_check.elf)
  set_tests_properties(firmware.pid_avr_build PROPERTIES LABELS firmware)
  # The serial protocol is the same source on the host and in the firmware (docs/protocol.md).
  add_test(NAME firmware.protocol_avr_build
    COMMAND ${ARMKIT_AVR_GXX} -mmcu=atmega2560 -std=gnu++14 -Os -Wall -Wextra -Wpedantic -Wshadow
            -Wold-style-cast -Werror -I${PROJECT_SOURCE_DIR}/include
            -c ${PROJECT_SOURCE_DIR}/src/drivers/protocol.cpp
            -o ${CMAKE_CURRENT_BINARY_DIR}/protocol_avr.o)
  set_tests_properties(firmware.protocol_avr_build PROPERTIES LABELS firmware)
  # ... and produces the same bytes there (16-bit int): run in simavr when it is installed.
  find_program(ARMKIT_SIMAVR simavr)
  if(ARMKIT_SIMAVR)
    add_test(NAME firmware.protocol_avr_run
      COMMAND ${CMAKE_COMMAND} -DAVR_GXX=${ARMKIT_AVR_GXX} -DSIMAVR=${ARMKIT_SIMAVR}
              -DSRC=${PROJECT_SOURCE_DIR} -DELF=${CMAKE_CURRENT_BINARY_DIR}/protocol_avr_check.elf
              -DSOURCES=tests/drivers/protocol_avr_check.cpp,src/drivers/protocol.cpp
              "-DPASS_TEXT=protocol avr: PASS" -P ${CMAKE_CURRENT_SOURCE_DIR}/avr_run.cmake)
    set_tests_properties(firmware.protocol_avr_run PROPERTIES LABELS firmware)
    # Fixed's AVR multiply (assembly) against its portable version, on the simulated chip.
    add_test(NAME firmware.fixed_avr_run
      COMMAND ${CMAKE_COMMAND} -DAVR_GXX=${ARMKIT_AVR_GXX} -DSIMAVR=${ARMKIT_SIMAVR}
              -DSRC=${PROJECT_SOURCE_DIR} -DELF=${CMAKE_CURRENT_BINARY_DIR}/fixed_avr_check.elf
              -DSOURCES=tests/control/fixed_avr_check.cpp "-DPASS_TEXT=fixed avr: PASS"
              -P ${CMAKE_CURRENT_SOURCE_DIR}/avr_run.cmake)
    set_tests_properties(firmware.fixed_avr_run PROPERTIES LABELS firmware)
    # The firmware's AVR-only joint arithmetic and PID (assembly multiplies) against the portable
    # code and Pid<Q16>, on the simulated chip.
    add_test(NAME firmware.joint_math_avr_run
      COMMAND ${CMAKE_COMMAND} -DAVR_GXX=${ARMKIT_AVR_GXX} -DSIMAVR=${ARMKIT_SIMAVR}
              -DSRC=${PROJECT_SOURCE_DIR} -DELF=${CMAKE_CURRENT_BINARY_DIR}/joint_math_avr_check.elf
              -DSOURCES=tests/firmware/joint_math_avr_check.cpp "-DPASS_TEXT=joint math avr: PASS"
              -DFLAGS=-DF_CPU=16000000UL,-I${PROJECT_SOURCE_DIR}/firmware/src
              -P ${CMAKE_CURRENT_SOURCE_DIR}/avr_run.cmake)
    set_tests_properties(firmware.joint_math_avr_run PROPERTIES LABELS firmware)
  endif()
endif()

# The firmware's pure logic (joint arithmetic, fault monitors) on the host; the sources are the
# firmware's own (firmware/src), compiled for the ATmega2560 by the `firmware` target.
armkit_test(armkit_firmware_logic_tests
  SOURCES firmware/joint_math_test.cpp firmware/joint_pid_test.cpp firmware/joint_control_test.cpp
          ${PROJECT_SOURCE_DIR}/firmware/src/safety.cpp
  LABELS unit
  LIBS armkit::drivers)
target_include_directories(armkit_firmware_logic_tests PRIVATE ${PROJECT_SOURCE_DIR}/firmware/src)

# The serial protocol shared by the host driver and the firmware.
# The serial driver against a scripted device on a pty.
armkit_test(armkit_serial_driver_tests
  SOURCES drivers/serial_driver_test.cpp
  LABELS unit
  LIBS armkit::drivers util)

armkit_test(armkit_protocol_tests
  SOURCES drivers/protocol_test.cpp
  LABELS unit
  LIBS armkit::drivers)

armkit_test(armkit_device_clock_tests
  SOURCES drivers/device_clock_test.cpp
  LABELS unit
  LIBS armkit::drivers)

# The bill of materials reader and the power budget.
armkit_test(armkit_bom_tests
  SOURCES unit/bom_test.cpp
  LABELS unit
  LIBS armkit::model)

# armkit_io, the internal YAML/JSON/file wrapper every layer links privately.
armkit_test(armkit_io_tests
  SOURCES unit/io_test.cpp
  LABELS unit
  LIBS armkit_io)
# Input bounds of the readers (issue 30): the io wrapper and the model layer's readers.
armkit_test(armkit_input_bounds_tests
  SOURCES unit/input_bounds_test.cpp
  LABELS unit
  LIBS armkit_io armkit::model armkit::task armkit::plan)

armkit_test(armkit_ik_tests
  SOURCES unit/ik_test.cpp
  LABELS unit
  LIBS armkit::ik)

# control-bench's definitions (overshoot, settling, recovery, oscillation, repeatability, uptime)
# on synthetic signals.
armkit_test(armkit_control_metrics_tests
  SOURCES unit/control_metrics_test.cpp
  LABELS unit
  LIBS armkit_bench)

# control-bench on the units of an arm factory (quick mode, on the shipped mega6).
armkit_test(armkit_control_bench_tests
  SOURCES control/control_bench_test.cpp
  LABELS "bench;files"
  LIBS armkit_bench)

# The OMPL benchmark-log writer; its read-back test runs python3 (stdlib only) when found.
armkit_test(armkit_ompl_log_tests
  SOURCES unit/ompl_log_test.cpp
  LABELS unit
  LIBS armkit_bench)
# plan-bench's per-family table (search, simplification and final check apart).
armkit_test(armkit_plan_bench_tests
  SOURCES unit/plan_bench_table_test.cpp
  LABELS unit
  LIBS armkit_bench)
find_package(Python3 COMPONENTS Interpreter QUIET)
target_compile_definitions(armkit_ompl_log_tests PRIVATE
  ARMKIT_TEST_PYTHON="$<$<BOOL:${Python3_Interpreter_FOUND}>:${Python3_EXECUTABLE}>")
# The viewer's data and page (armkit::view): packing, the carried objects, bad reports and logs.
armkit_test(armkit_view_tests
  SOURCES unit/view_test.cpp
  LABELS "unit;files"
  LIBS armkit::view armkit::task armkit_io)
target_include_directories(armkit_view_tests PRIVATE ${PROJECT_SOURCE_DIR}/src/view)
armkit_test(armkit_collision_tests
  SOURCES unit/collision_test.cpp unit/planning_test.cpp unit/timed_path_test.cpp
          unit/certified_motion_test.cpp unit/shape_contact_test.cpp
          unit/connect_search_test.cpp unit/moveit_request_test.cpp unit/mesh_loading_test.cpp
          unit/setup_cache_test.cpp
  LABELS unit
  LIBS armkit::planning)
# The exact triangle tests (a private header) are compared with FCL; the search is private too.
target_include_directories(armkit_collision_tests PRIVATE ${PROJECT_SOURCE_DIR}/src/collision
                                                          ${PROJECT_SOURCE_DIR}/src/planning)
# The set-up cache test compares FCL hierarchies node by node.
target_link_libraries(armkit_collision_tests PRIVATE fcl)

# armkit's search as an OMPL planner, run by OMPL's own Benchmark (the planner is private to the
# planning layer, so the test sees its source folder and OMPL).
armkit_test(armkit_ompl_planner_tests
  SOURCES unit/ompl_planner_test.cpp
  LABELS unit
  LIBS armkit::planning)
list(GET OMPL_LIBRARIES 0 ARMKIT_TEST_OMPL_LIBRARY)
target_link_libraries(armkit_ompl_planner_tests PRIVATE ${ARMKIT_TEST_OMPL_LIBRARY})
target_include_directories(armkit_ompl_planner_tests PRIVATE ${PROJECT_SOURCE_DIR}/src/planning)
target_include_directories(armkit_ompl_planner_tests SYSTEM PRIVATE ${OMPL_INCLUDE_DIR})
target_compile_definitions(armkit_ompl_planner_tests PRIVATE
  ARMKIT_TEST_PYTHON="$<$<BOOL:${Python3_Interpreter_FOUND}>:${Python3_EXECUTABLE}>")

armkit_test(armkit_shared_tests
  SOURCES shared/shared_robots_test.cpp shared/kdl_fk_test.cpp shared/moveit_io_shared_test.cpp
  LABELS shared
  LIBS armkit::planning armkit_kdl_peer)

armkit_test(armkit_task_tests
  SOURCES task/task_test.cpp task/timed_segment_test.cpp
  LABELS files
  LIBS armkit::task nlohmann_json::nlohmann_json)
target_include_directories(armkit_task_tests PRIVATE ${PROJECT_SOURCE_DIR}/src/task)
armkit_test(armkit_task_shared_tests
  SOURCES task/task_shared_test.cpp
  LABELS shared
  LIBS armkit::task)

armkit_test(armkit_industrial_drive_tests
  SOURCES control/industrial_drive_test.cpp
  LABELS files
  LIBS armkit::sim)

# The simulated gripper that holds by contact and the grasp monitor, on a small arm built in code.
armkit_test(armkit_contact_gripper_tests
  SOURCES control/contact_gripper_test.cpp
  LABELS unit
  LIBS armkit::sim nlohmann_json::nlohmann_json)

armkit_test(armkit_contact_gripper_shared_tests
  SOURCES control/contact_gripper_shared_test.cpp
  LABELS shared
  LIBS armkit::sim armkit::task armkit::execution)

# The simulated arm, the controllers and the executor on the shipped mega6.
armkit_test(armkit_sim_control_tests
  SOURCES control/sim_control_test.cpp
  LABELS files
  LIBS armkit::sim armkit::task armkit::execution nlohmann_json::nlohmann_json)

# The as-built arm and calibration in the loop on the shipped mega6.
armkit_test(armkit_as_built_tests
  SOURCES control/as_built_test.cpp
  LABELS files
  LIBS armkit::sim)

# Hardware in the loop (armkit::hil, only with simavr): the harness against a small test program
# built here with avr-gcc (tests/hil/test_firmware), and against the real firmware's ELF when it
# is in the build tree. Tests skip when an ELF is missing.
if(TARGET armkit_hil)
  armkit_test(armkit_hil_tests SOURCES hil/hil_test.cpp LABELS "firmware;hil"
    LIBS armkit::hil armkit::drivers)
  find_program(ARMKIT_AVR_GCC avr-gcc)
  set(hil_test_fw "${CMAKE_CURRENT_BINARY_DIR}/hil/hil_test_fw.elf")
  if(ARMKIT_AVR_GCC)
    add_custom_command(OUTPUT ${hil_test_fw}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/hil
      COMMAND ${ARMKIT_AVR_GCC} -mmcu=atmega2560 -DF_CPU=16000000UL -Os -std=gnu11 -Wall -Wextra
              -Werror ${CMAKE_CURRENT_SOURCE_DIR}/hil/test_firmware/hil_test_fw.c -o ${hil_test_fw}
      DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hil/test_firmware/hil_test_fw.c
      COMMENT "avr-gcc: HIL test firmware")
    add_custom_target(armkit_hil_test_fw ALL DEPENDS ${hil_test_fw})
    add_dependencies(armkit_hil_tests armkit_hil_test_fw)
  endif()
  target_compile_definitions(armkit_hil_tests PRIVATE ARMKIT_HIL_TEST_FW="${hil_test_fw}"
    ARMKIT_FIRMWARE_ELF="${PROJECT_BINARY_DIR}/firmware/armkit_mega.elf")
  # The shipped pick-and-place on the firmware in lockstep (make_rig, HilLockstepDriver).
  armkit_test(armkit_hil_lockstep_tests SOURCES hil/hil_lockstep_test.cpp LABELS "firmware;hil"
    LIBS armkit::hil armkit::execution armkit::task armkit::model)
  target_compile_definitions(armkit_hil_lockstep_tests PRIVATE
    ARMKIT_FIRMWARE_ELF="${PROJECT_BINARY_DIR}/firmware/armkit_mega.elf")
  # Issue 24: `calibrate_device` on the firmware driving a drawn as-built unit, errors before and
  # after (calibrate_on_emulator).
  armkit_test(armkit_hil_calibration_tests SOURCES hil/hil_calibration_test.cpp
    LABELS "firmware;hil" LIBS armkit::execution armkit::task)
  target_compile_definitions(armkit_hil_calibration_tests PRIVATE
    ARMKIT_FIRMWARE_ELF="${PROJECT_BINARY_DIR}/firmware/armkit_mega.elf")
endif()

# The control layer's servo thermal model and safety monitor.
armkit_test(armkit_safety_tests
  SOURCES control/safety_test.cpp
  LABELS unit
  LIBS armkit::control)

armkit_test(armkit_mega6_tests
  SOURCES shared/mega6_test.cpp shared/mega6_bom_test.cpp
  LABELS files
  LIBS armkit::kinematics)

# The CLI: exit codes and messages.
add_test(NAME cli.version COMMAND armkit --version)
set_tests_properties(cli.version PROPERTIES LABELS cli PASS_REGULAR_EXPRESSION "armkit [0-9]+\\.[0-9]+")
add_test(NAME cli.model_bom_mega6 COMMAND armkit model bom mega6)
set_tests_properties(cli.model_bom_mega6 PROPERTIES LABELS "cli;files"
  PASS_REGULAR_EXPRESSION "Table 2 comparison.*power budget")
add_test(NAME cli.model_bom_bad_input_exit_2 COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
  -DARGS=model\;bom\;${PROJECT_SOURCE_DIR}/robots/mega6/servos.yaml -DEXPECT_RC=2
  "-DEXPECT_TEXT=servos.yaml:14:1: bill of materials: unknown key 'classes'"
  -P ${PROJECT_SOURCE_DIR}/tests/cli/expect.cmake)
set_tests_properties(cli.model_bom_bad_input_exit_2 PROPERTIES LABELS "cli;files")
add_test(NAME cli.model_info_mega6 COMMAND armkit model info mega6 --torque-budget)
set_tests_properties(cli.model_info_mega6 PROPERTIES LABELS "cli;files" PASS_REGULAR_EXPRESSION "torque budget")
add_test(NAME cli.model_info_mega6_scenario_tool COMMAND armkit model info mega6 --scenario
  ${PROJECT_SOURCE_DIR}/scenarios/mega6/pick_place.yaml)
set_tests_properties(cli.model_info_mega6_scenario_tool PROPERTIES LABELS "cli;files"
  PASS_REGULAR_EXPRESSION "tip       tool0 at \\[0, 0, 0.075\\] m in the frame of flange.*hardware  flange's geometry spans TCP z -0.075 to 0.01 m")
add_test(NAME cli.fk_mega6 COMMAND armkit fk mega6 --joints 0,0,0,0,0,0 --json)
set_tests_properties(cli.fk_mega6 PROPERTIES LABELS "cli;files" PASS_REGULAR_EXPRESSION "\"xyz\"")
add_test(NAME cli.bad_file_exit_2 COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
  -DARGS=model\;check\;${PROJECT_SOURCE_DIR}/tests/data/bad_parent.urdf -DEXPECT_RC=2
  -DEXPECT_TEXT=bad_parent.urdf:9 -P ${PROJECT_SOURCE_DIR}/tests/cli/expect.cmake)
add_test(NAME cli.model_check_reads_meshes_exit_2 COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
  -DARGS=model\;check\;${PROJECT_SOURCE_DIR}/tests/data/junk_mesh.urdf -DEXPECT_RC=2
  "-DEXPECT_TEXT=junk_mesh.stl: cannot read mesh" -P ${PROJECT_SOURCE_DIR}/tests/cli/expect.cmake)
set_tests_properties(cli.model_check_reads_meshes_exit_2 PROPERTIES LABELS "cli;files")
add_test(NAME cli.fk_wrong_count_exit_2 COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
  -DARGS=fk\;mega6\;--joints\;1,2 -DEXPECT_RC=2 -DEXPECT_TEXT=expected\ 6\ values
  -P ${PROJECT_SOURCE_DIR}/tests/cli/expect.cmake)
add_test(NAME cli.calibrate_sim COMMAND armkit calibrate --sim
  ${PROJECT_SOURCE_DIR}/robots/mega6/mega6.urdf --units 1 --poses 2)
set_tests_properties(cli.calibrate_sim PROPERTIES LABELS "cli;files"
  PASS_REGULAR_EXPRESSION "unit 0 .*before.*joints.*\\+kinematic")
add_test(NAME cli.calibrate_sim_bad_robot_exit_2 COMMAND ${CMAKE_COMMAND}
  -DARMKIT=$<TARGET_FILE:armkit>
  -DARGS=calibrate\;--sim\;${PROJECT_SOURCE_DIR}/tests/data/bad_parent.urdf -DEXPECT_RC=2
  -DEXPECT_TEXT=bad_parent.urdf:9 -P ${PROJECT_SOURCE_DIR}/tests/cli/expect.cmake)
set_tests_properties(cli.calibrate_sim_bad_robot_exit_2 PROPERTIES LABELS "cli;files")
add_test(NAME cli.unknown_option_exit_2 COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
  -DARGS=model\;info\;mega6\;--bogus -DEXPECT_RC=2 -DEXPECT_TEXT=bogus
  -P ${PROJECT_SOURCE_DIR}/tests/cli/expect.cmake)
# IK benchmark smoke runs: a few hundred samples on mega6 and on one shared robot.
add_test(NAME bench.ik_smoke_mega6 COMMAND armkit ik-bench --urdf mega6 --base base_link --tip tool0
  --samples 300 --quiet --solvers armkit,analytic,lm,slsqp,pinv,kdl_nr_jl,kdl_lma --budget-ms 2
  --json ${CMAKE_CURRENT_BINARY_DIR}/ik_smoke_mega6.json)
set_tests_properties(bench.ik_smoke_mega6 PROPERTIES LABELS bench PASS_REGULAR_EXPRESSION "armkit +100.00%")
add_test(NAME bench.ik_smoke_ur5 COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
  -DURDF=${ARMKIT_SHARED_DIR}/robots/ur5/ur5.urdf -P ${PROJECT_SOURCE_DIR}/tests/cli/ik_smoke_shared.cmake)
set_tests_properties(bench.ik_smoke_ur5 PROPERTIES LABELS "bench;shared" SKIP_REGULAR_EXPRESSION "skipped:")
# Planning benchmark smoke runs: 3 MotionBenchMaker problems per scene family, one seed.
foreach(robot ur5 panda)
  add_test(NAME bench.plan_smoke_${robot} COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
    -DSHARED=${ARMKIT_SHARED_DIR} -DROBOT=${robot} -DOUT_DIR=${CMAKE_CURRENT_BINARY_DIR}
    -P ${PROJECT_SOURCE_DIR}/tests/cli/plan_smoke_shared.cmake)
  set_tests_properties(bench.plan_smoke_${robot} PROPERTIES LABELS "bench;shared"
    SKIP_REGULAR_EXPRESSION "skipped:" TIMEOUT 300)
endforeach()
add_test(NAME cli.collision_bench_ur5 COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
  -DARGS=collision-bench\;--robot\;${ARMKIT_SHARED_DIR}/robots/vamp_ur5/ur5.urdf\;--srdf\;${ARMKIT_SHARED_DIR}/robots/vamp_ur5/ur5.srdf\;--problems\;${ARMKIT_SHARED_DIR}/problems/mbm/ur5/table_pick_ur5\;--max-problems\;2\;--samples\;500
  -DEXPECT_RC=0 -DEXPECT_TEXT=fcl_all_pairs -DREQUIRE=${ARMKIT_SHARED_DIR}/problems/mbm/ur5
  -P ${PROJECT_SOURCE_DIR}/tests/cli/expect.cmake)
set_tests_properties(cli.collision_bench_ur5 PROPERTIES LABELS "cli;shared" SKIP_REGULAR_EXPRESSION "skipped:")
# Issue 32: the paths that touched between the 0.01 rad check points (plan-request, seed 1) are
# certified and clean when plain FCL samples them at 0.0005 rad (--dense-check fails the run
# otherwise).
foreach(case "ur5;table_pick_ur5;0039" "ur5;bookshelf_small_ur5;0097"
             "panda;bookshelf_small_panda;0002" "panda;bookshelf_small_panda;0077")
  list(GET case 0 robot)
  list(GET case 1 family)
  list(GET case 2 number)
  set(dir ${ARMKIT_SHARED_DIR}/problems/mbm/${robot}/${family})
  set(model ${ARMKIT_SHARED_DIR}/robots/vamp_${robot}/${robot})
  add_test(NAME cli.certified_${family}_${number} COMMAND ${CMAKE_COMMAND}
    -DARMKIT=$<TARGET_FILE:armkit>
    -DARGS=plan-request\;--robot\;${model}.urdf\;--srdf\;${model}.srdf\;--scene\;${dir}/scene${number}.yaml\;--request\;${dir}/request${number}.yaml\;--seed\;1\;--dense-check\;0.0005
    "-DEXPECT_TEXT=rad, certified," -DEXPECT_RC=0 -DREQUIRE=${dir}
    -P ${PROJECT_SOURCE_DIR}/tests/cli/expect.cmake)
  set_tests_properties(cli.certified_${family}_${number} PROPERTIES LABELS "cli;shared"
    SKIP_REGULAR_EXPRESSION "skipped:" TIMEOUT 120)
endforeach()
add_test(NAME cli.plan_request_ur5 COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
  -DARGS=plan-request\;--robot\;${ARMKIT_SHARED_DIR}/robots/vamp_ur5/ur5.urdf\;--srdf\;${ARMKIT_SHARED_DIR}/robots/vamp_ur5/ur5.srdf\;--scene\;${ARMKIT_SHARED_DIR}/problems/mbm/ur5/box_ur5/scene0003.yaml\;--request\;${ARMKIT_SHARED_DIR}/problems/mbm/ur5/box_ur5/request0003.yaml\;--seed\;3
  -DEXPECT_RC=0 -DEXPECT_TEXT=success -DREQUIRE=${ARMKIT_SHARED_DIR}/problems/mbm/ur5
  -P ${PROJECT_SOURCE_DIR}/tests/cli/expect.cmake)
set_tests_properties(cli.plan_request_ur5 PROPERTIES LABELS "cli;shared" SKIP_REGULAR_EXPRESSION "skipped:")
add_test(NAME cli.plan_request_bad_scene_exit_2 COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
  -DARGS=plan-request\;--robot\;${ARMKIT_SHARED_DIR}/robots/vamp_ur5/ur5.urdf\;--srdf\;${ARMKIT_SHARED_DIR}/robots/vamp_ur5/ur5.srdf\;--scene\;${PROJECT_SOURCE_DIR}/tests/data/bad_scene.yaml\;--request\;${ARMKIT_SHARED_DIR}/problems/mbm/ur5/box_ur5/request0003.yaml
  -DEXPECT_RC=2 -DEXPECT_TEXT=bad_scene.yaml:6:29 -DREQUIRE=${ARMKIT_SHARED_DIR}/problems/mbm/ur5
  -P ${PROJECT_SOURCE_DIR}/tests/cli/expect.cmake)
set_tests_properties(cli.plan_request_bad_scene_exit_2 PROPERTIES LABELS "cli;shared" SKIP_REGULAR_EXPRESSION "skipped:")
# MoveIt problems for mega6 (tests/data/moveit_mega6): a benchmark run, and bad input that must be
# refused before any planning: a goal beyond a limit, an unknown goal joint, a resolution under
# kMinResolution, an output file that cannot be written.
set(MEGA6_URDF ${PROJECT_SOURCE_DIR}/robots/mega6/mega6.urdf)
set(MEGA6_MOVEIT ${PROJECT_SOURCE_DIR}/tests/data/moveit_mega6)
# cli.NAME tests run through tests/cli/expect.cmake, one per "NAME|EXIT CODE|TEXT|ARG;ARG;..."
# case (each case one argument: ARGN would split it at its semicolons). With TIMEOUT > 0 a run
# past TIMEOUT seconds fails.
function(armkit_cli_cases timeout)
  math(EXPR last "${ARGC} - 1")
  foreach(i RANGE 1 ${last})
    string(REPLACE "|" ";" parts "${ARGV${i}}")
    list(GET parts 0 name)
    list(GET parts 1 rc)
    list(GET parts 2 text)
    list(SUBLIST parts 3 -1 args)
    string(REPLACE ";" "\\;" args "${args}")
    set(limit "")
    if(timeout GREATER 0)
      set(limit -DTIMEOUT=${timeout})
    endif()
    add_test(NAME cli.${name} COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit> -DARGS=${args}
      -DEXPECT_RC=${rc} "-DEXPECT_TEXT=${text}" ${limit} -P ${PROJECT_SOURCE_DIR}/tests/cli/expect.cmake)
    set_tests_properties(cli.${name} PROPERTIES LABELS "cli;files")
    if(timeout GREATER 0)
      math(EXPR ctest_limit "${timeout} + 30")
      set_tests_properties(cli.${name} PROPERTIES TIMEOUT ${ctest_limit})
    endif()
  endforeach()
endfunction()
armkit_cli_cases(0
    "plan_bench_mega6|0|valid 1, seeds 2|plan-bench;--robot;${MEGA6_URDF};--problems;${MEGA6_MOVEIT}/ok;--seeds;2"
    "plan_bench_goal_out_of_limits_exit_2|2|goal out of limits: joint 'base_yaw' at 3|plan-bench;--robot;${MEGA6_URDF};--problems;${MEGA6_MOVEIT}/goal_out;--seeds;1"
    "plan_request_unknown_joint_exit_2|2|request_unknown_joint.yaml:11:22: goal_constraints: joint 'elbw'|plan-request;--robot;${MEGA6_URDF};--scene;${MEGA6_MOVEIT}/ok/scene0001.yaml;--request;${MEGA6_MOVEIT}/request_unknown_joint.yaml"
    "plan_bench_tiny_resolution_exit_2|2|--resolution: must be [0.0001, 0.01]|plan-bench;--robot;${MEGA6_URDF};--problems;${MEGA6_MOVEIT}/ok;--resolution;1e-9"
    "plan_bench_json_no_directory_exit_2|2|cannot write (no directory|plan-bench;--robot;${MEGA6_URDF};--problems;${MEGA6_MOVEIT}/ok;--seeds;1;--json;${CMAKE_CURRENT_BINARY_DIR}/no_such_dir/out.json")
# A full disk (Linux's /dev/full): the write error is reported with its reason.
add_test(NAME cli.plan_bench_full_disk_exit_2 COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
  -DARGS=plan-bench\;--robot\;${MEGA6_URDF}\;--problems\;${MEGA6_MOVEIT}/ok\;--seeds\;1\;--json\;/dev/full
  -DEXPECT_RC=2 "-DEXPECT_TEXT=/dev/full: cannot write (No space left on device)" -DREQUIRE=/dev/full
  -P ${PROJECT_SOURCE_DIR}/tests/cli/expect.cmake)
set_tests_properties(cli.plan_bench_full_disk_exit_2 PROPERTIES LABELS "cli;files"
  SKIP_REGULAR_EXPRESSION "skipped:")
# Unbounded work and numeric options (issue 30): each case once ran forever, aborted or was
# accepted; now it finishes, or exits 2 naming the option or file and the allowed range. A run
# past TIMEOUT seconds fails. (An unbalanced "]" would split a case: the texts stop before it.)
set(PICK_PLACE ${PROJECT_SOURCE_DIR}/scenarios/mega6/pick_place.yaml)
armkit_cli_cases(60
    "ik_bench_odd_threads|0| 3: |ik-bench;--urdf;${MEGA6_URDF};--samples;30;--solvers;armkit;--quiet;--threads;3"
    "ik_bench_threads_out_of_range_exit_2|2|--threads: must be in [1, 256], got 100000|ik-bench;--urdf;${MEGA6_URDF};--samples;30;--threads;100000"
    "ik_bench_samples_out_no_directory_exit_2|2|no_such_dir/s.txt: cannot write (no directory|ik-bench;--urdf;${MEGA6_URDF};--samples;30;--solvers;armkit;--quiet;--samples-out;${CMAKE_CURRENT_BINARY_DIR}/no_such_dir/s.txt"
    "ik_unknown_mode_exit_2|2|--mode: bogus not in {first,closest,all}|ik;mega6;--xyz;0.2,0,0.2;--mode;bogus"
    "ik_bench_bad_scene_exit_2|2|bad_scene.yaml:6:29|ik-bench;--urdf;${MEGA6_URDF};--samples;10;--scene;${PROJECT_SOURCE_DIR}/tests/data/bad_scene.yaml"
    "ik_bench_unknown_track_exit_2|2|--track: orbit not in|ik-bench;--urdf;${MEGA6_URDF};--track;orbit"
    "hil_negative_seconds_exit_2|2|--seconds: must be (0, 1e+06|hil;--seconds;-1"
    "hil_nan_seconds_exit_2|2|--seconds: expected a finite number (0, 1e+06|hil;--seconds;nan"
    "run_payload_nan_exit_2|2|--payload: expected a finite number [0, 10], got 'nan'|run;${PICK_PLACE};--payload;nan"
    "control_bench_payload_nan_exit_2|2|--payload: expected a finite number [0, 5], got 'nan'|control-bench;--quick;--payload;nan"
    "control_bench_unknown_calibration_exit_2|2|--calibration: expected kinematic, joints or none, got 'full'|control-bench;--quick;--arm;as-built;--calibration;full"
    "control_bench_unknown_arm_exit_2|2|--arm: expected nominal or as-built, got 'built'|control-bench;--quick;--arm;built"
    "control_bench_units_out_of_range_exit_2|2|--units in 1..100|control-bench;--quick;--units;0"
    "control_bench_hil_as_built_exit_2|2|--driver hil runs on the nominal arm only|control-bench;--quick;--arm;as-built;--driver;hil"
    "run_as_built_unit_out_of_range_exit_2|2|--unit: expected 1..1000, got 0|run;${PICK_PLACE};--arm;as-built;--unit;0"
    "run_unit_without_as_built_exit_2|2|--unit and --calibration need --arm as-built|run;${PICK_PLACE};--unit;3"
    "run_as_built_unknown_calibration_exit_2|2|--calibration: expected kinematic, joints or none, got 'full'|run;${PICK_PLACE};--arm;as-built;--calibration;full"
    "run_as_built_serial_exit_2|2|the serial driver has no as-built unit|run;${PICK_PLACE};--arm;as-built;--driver;serial;--port;/dev/null"
    "plan_check_huge_time_limit_exit_2|2|huge_time_limit.yaml:16:37: planner.time_limit: must be in (0, 3600|plan;${PROJECT_SOURCE_DIR}/tests/data/huge_time_limit.yaml;--check")
# Issue 24: `armkit calibrate --hil` (a drawn unit on the emulator) with bad options.
armkit_cli_cases(0
    "calibrate_hil_and_sim_exit_2|2|--sim excludes --hil|calibrate;--sim;${MEGA6_URDF};--hil;${MEGA6_URDF}"
    "calibrate_hil_no_firmware_exit_2|2|no_such.elf: no firmware image|calibrate;--hil;${MEGA6_URDF};--firmware;${CMAKE_CURRENT_BINARY_DIR}/no_such.elf"
    "calibrate_hil_no_servo_data_exit_2|2|no servos.yaml beside it|calibrate;--hil;${PROJECT_SOURCE_DIR}/tests/data/bad_parent.urdf;--firmware;${MEGA6_URDF}"
    "run_as_built_hil_kinematic_exit_2|2|the kinematic calibration needs --driver sim|run;${PROJECT_SOURCE_DIR}/scenarios/mega6/pick_place.yaml;--arm;as-built;--driver;hil;--calibration;kinematic;--firmware;${MEGA6_URDF}")
# Issue 24: a scenario executed on a drawn as-built unit, calibrated as control-bench does.
armkit_cli_cases(300
    "run_as_built_unit|0|the simulated arm is as-built unit 2 of|run;${PICK_PLACE};--arm;as-built;--unit;2;--controller;pid")
# Wrong exit codes and silently wrong data (issue 30): a list as a YAML key (in a scenario, in a
# joint_limits.yaml found beside a URDF), a JSON number beyond a double, waypoint cells with
# letters after the number, an unparsable first waypoint taken for a header, a waypoint outside
# the limits: each once exited 1 with no file or was accepted; now exit 2 at the line.
set(DATA ${PROJECT_SOURCE_DIR}/tests/data)
armkit_cli_cases(0
    "plan_check_list_key_exit_2|2|list_key_scenario.yaml:19:1: scenario: expected a name as key, found a list|plan;${DATA}/list_key_scenario.yaml;--check"
    "model_check_limits_sidecar_list_key_exit_2|2|joint_limits.yaml:3:3: joint_limits: expected a name as key|model;check;${DATA}/limits_sidecar/arm.urdf"
    "execute_plan_number_overflow_exit_2|2|plan_number_overflow.json:3: number 1e999 is beyond the range of a double|execute;${DATA}/plan_number_overflow.json"
    "traj_time_number_prefix_exit_2|2|waypoints_number_prefix.csv:3: value 1: expected a number, found '0.2abc'|traj-time;${DATA}/waypoints_number_prefix.csv"
    "traj_time_bad_first_row_exit_2|2|waypoints_bad_first_row.csv:2: value 1: expected a number, found 'zero'|traj-time;${DATA}/waypoints_bad_first_row.csv"
    "traj_time_outside_limits_exit_2|2|waypoints_outside_limits.csv:3: joint 'base_yaw' at 3.5 is outside its limits|traj-time;${DATA}/waypoints_outside_limits.csv"
    "traj_time_directory_exit_2|2|data: cannot read (it is a directory)|traj-time;${DATA}")
# Broken meshes (issue 30): an assertion in assimp, NaN or far vertices, a file that makes assimp
# allocate without bound, a scale of 1e300: each is exit 2 naming the line that names the mesh.
set(MESH_DATA ${PROJECT_SOURCE_DIR}/tests/data/mesh)
armkit_cli_cases(60
    "model_check_mesh_assert_exit_2|2|dup_line.urdf:6: |model;check;${MESH_DATA}/dup_line.urdf"
    "model_check_mesh_crash_text_exit_2|2|dup_line.dae: cannot read mesh: the mesh reader (assimp) crashed|model;check;${MESH_DATA}/dup_line.urdf"
    "model_check_mesh_nan_vertex_exit_2|2|nan_vertex.dae: cannot read mesh: vertex 0 is (nan, nan, nan): not finite|model;check;${MESH_DATA}/nan_vertex.urdf"
    "model_check_mesh_far_vertex_exit_2|2|far_vertex.urdf:6: |model;check;${MESH_DATA}/far_vertex.urdf"
    "model_check_mesh_memory_bomb_exit_2|2|memory_bomb.dae: cannot read mesh: |model;check;${MESH_DATA}/memory_bomb.urdf"
    "plan_check_mesh_huge_scale_exit_2|2|huge_scale.yaml:8:23: |plan;${MESH_DATA}/huge_scale.yaml;--check")
# Scenarios: every shipped one plans through the CLI; the shared-robot ones skip without ../shared.
# Control (issue 7): plan then execute on the simulated arm; a bad plan file; the control bench.
add_test(NAME cli.run_mega6_pick_place COMMAND armkit run ${PROJECT_SOURCE_DIR}/scenarios/mega6/pick_place.yaml
  --json ${CMAKE_CURRENT_BINARY_DIR}/pick_place.execution.json)
set_tests_properties(cli.run_mega6_pick_place PROPERTIES LABELS "cli;files" PASS_REGULAR_EXPRESSION "executed in")
# The heavy parts (two 0.425 kg steel bars) on the simulated arm: held by contact, no drop.
add_test(NAME cli.run_mega6_heavy_pick COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
  -DSCENARIO=${PROJECT_SOURCE_DIR}/scenarios/mega6/heavy_pick.yaml -DDRIVER=sim -DLOCATION=host
  -DCONTROLLER=hybrid -DREPORT=${CMAKE_CURRENT_BINARY_DIR}/heavy_pick.execution.json
  -P ${PROJECT_SOURCE_DIR}/tests/cli/hil_run_device.cmake)
set_tests_properties(cli.run_mega6_heavy_pick PROPERTIES LABELS "cli;files"
  PASS_REGULAR_EXPRESSION "run: PASS" FAIL_REGULAR_EXPRESSION "CMake Error")
add_test(NAME cli.execute_bad_plan_exit_2 COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
  -DARGS=execute\;${PROJECT_SOURCE_DIR}/tests/data/bad_plan.json -DEXPECT_RC=2
  -DEXPECT_TEXT=bad_plan.json:4 -P ${PROJECT_SOURCE_DIR}/tests/cli/expect.cmake)
set_tests_properties(cli.execute_bad_plan_exit_2 PROPERTIES LABELS cli)
add_test(NAME cli.execute_unknown_controller_exit_2 COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
  -DARGS=run\;${PROJECT_SOURCE_DIR}/scenarios/mega6/pick_place.yaml\;--controller\;lqr -DEXPECT_RC=2
  -DEXPECT_TEXT=open-loop,\ pid\ or\ hybrid -P ${PROJECT_SOURCE_DIR}/tests/cli/expect.cmake)
set_tests_properties(cli.execute_unknown_controller_exit_2 PROPERTIES LABELS "cli;files")
# An output that names an input (also by another path) is refused before anything is written.
set(PICK_PLACE ${PROJECT_SOURCE_DIR}/scenarios/mega6/pick_place.yaml)
set(WAYPOINTS ${PROJECT_SOURCE_DIR}/tests/data/waypoints_mega6.csv)
foreach(case
    "plan_output_is_input_exit_2|${PICK_PLACE}|plan;IN;-o;ALIAS"
    "run_output_is_input_exit_2|${PICK_PLACE}|run;IN;-o;IN"
    "run_log_is_input_exit_2|${PICK_PLACE}|run;IN;--log;ALIAS"
    "execute_log_is_input_exit_2|${PROJECT_SOURCE_DIR}/tests/data/bad_plan.json|execute;IN;--log;IN"
    "execute_json_is_input_exit_2|${PROJECT_SOURCE_DIR}/tests/data/bad_plan.json|execute;IN;--json;ALIAS"
    "traj_time_output_is_input_exit_2|${WAYPOINTS}|traj-time;IN;-o;IN"
    "traj_time_yaml_is_input_exit_2|${WAYPOINTS}|traj-time;IN;--yaml;ALIAS"
    "traj_time_csv_is_input_exit_2|${WAYPOINTS}|traj-time;IN;--csv;IN"
    "traj_time_output_is_robot_exit_2|${MEGA6_URDF}|traj-time;${WAYPOINTS};--robot;IN;-o;IN")
  string(REPLACE "|" ";" parts "${case}")
  list(GET parts 0 name)
  list(GET parts 1 input)
  list(SUBLIST parts 2 -1 args)
  string(REPLACE ";" "\\;" args "${args}")
  add_test(NAME cli.${name} COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit> -DARGS=${args}
    -DINPUT=${input} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/${name}
    -P ${PROJECT_SOURCE_DIR}/tests/cli/output_is_input.cmake)
  set_tests_properties(cli.${name} PROPERTIES LABELS "cli;files")
endforeach()
# The execution log replaces an existing file whole when the run ends, never in place.
add_test(NAME cli.execute_log_replaced_whole COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
  -DSCENARIO=${PICK_PLACE} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/execute_log_replaced
  -P ${PROJECT_SOURCE_DIR}/tests/cli/log_replaced.cmake)
set_tests_properties(cli.execute_log_replaced_whole PROPERTIES LABELS "cli;files")
# `kill -9` during `plan`, again and again at moments spread over the run, the write included:
# the output is the previous plan or a complete new one, never a torn file.
add_test(NAME cli.plan_killed_leaves_previous_or_new COMMAND bash
  ${PROJECT_SOURCE_DIR}/tests/cli/kill_during_write.sh $<TARGET_FILE:armkit> ${PICK_PLACE}
  ${CMAKE_CURRENT_BINARY_DIR}/plan_killed 12)
set_tests_properties(cli.plan_killed_leaves_previous_or_new PROPERTIES LABELS "cli;files"
  PASS_REGULAR_EXPRESSION "12 kills: ")
add_test(NAME bench.control_smoke COMMAND armkit control-bench --quick --trials 2
  --json ${CMAKE_CURRENT_BINARY_DIR}/control_smoke.json)
set_tests_properties(bench.control_smoke PROPERTIES LABELS "bench;files" PASS_REGULAR_EXPRESSION "Table 1")

# Firmware and link (issue 8): the link bench in the emulator (smoke), a shipped plan through the
# HIL in real time over the pty, and the serial driver's refusal of a missing port.
if(TARGET armkit_hil)
  add_test(NAME bench.link_smoke COMMAND armkit link-bench --hil --quick
    --json ${CMAKE_CURRENT_BINARY_DIR}/link_smoke.json)
  set_tests_properties(bench.link_smoke PROPERTIES LABELS "bench;firmware;hil"
    PASS_REGULAR_EXPRESSION "HIL tracking")
  add_test(NAME hil.execute_pick_place COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
    -DSCENARIO=${PROJECT_SOURCE_DIR}/scenarios/mega6/pick_place.yaml -DWORK=${CMAKE_CURRENT_BINARY_DIR}/hil_exec
    -P ${PROJECT_SOURCE_DIR}/tests/cli/hil_execute.cmake)
  set_tests_properties(hil.execute_pick_place PROPERTIES LABELS "firmware;hil" TIMEOUT 120 RUN_SERIAL TRUE
    PASS_REGULAR_EXPRESSION "executed in" FAIL_REGULAR_EXPRESSION "CMake Error")
  # The same plan in one process: make_rig's emulator driver (the firmware on the simulated arm,
  # real time, over its pty), planned and executed in memory.
  add_test(NAME hil.run_emulator COMMAND armkit run ${PROJECT_SOURCE_DIR}/scenarios/mega6/pick_place.yaml
    --driver emulator --controller pid --json ${CMAKE_CURRENT_BINARY_DIR}/hil_run_emulator.json)
  set_tests_properties(hil.run_emulator PROPERTIES LABELS "firmware;hil" TIMEOUT 120 RUN_SERIAL TRUE
    PASS_REGULAR_EXPRESSION "pid controller \\(on the device\\) on the firmware in the emulator"
    FAIL_REGULAR_EXPRESSION "STOPPED")
  # control-bench --driver hil: Table 1 and Figures 2-4 with the firmware's controllers on the
  # device in the emulator (lockstep), beside the simulated host's (issue 23); every controller's
  # pick-and-place completes (open loop's too: its following error is a warning on the device).
  add_test(NAME hil.control_bench COMMAND armkit control-bench --quick --trials 1 --driver hil
    --json ${CMAKE_CURRENT_BINARY_DIR}/control_bench_hil.json)
  set_tests_properties(hil.control_bench PROPERTIES LABELS "bench;firmware;hil" TIMEOUT 300
    RUN_SERIAL TRUE PASS_REGULAR_EXPRESSION "Figures 3 and 4 HIL hybrid"
    FAIL_REGULAR_EXPRESSION "stopped:")
  # `--driver hil --controller hybrid`: the firmware's hybrid mode with the host's feedforward;
  # the report names the driver, the controller and where it ran, and the firmware's gripper pin
  # closes the simulated fingers: both cubes grasped by contact, placed within 3 mm, no drop
  # (issue 23).
  add_test(NAME hil.run_device_hybrid COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
    -DSCENARIO=${PROJECT_SOURCE_DIR}/scenarios/mega6/pick_place.yaml -DCONTROLLER=hybrid
    -DREPORT=${CMAKE_CURRENT_BINARY_DIR}/hil_run_device_hybrid.json
    -P ${PROJECT_SOURCE_DIR}/tests/cli/hil_run_device.cmake)
  set_tests_properties(hil.run_device_hybrid PROPERTIES LABELS "firmware;hil" TIMEOUT 120 RUN_SERIAL TRUE
    PASS_REGULAR_EXPRESSION "run: PASS" FAIL_REGULAR_EXPRESSION "CMake Error")
  # The same with two 0.425 kg steel bars (0.85 kg in all, issue 23).
  add_test(NAME hil.run_device_hybrid_heavy COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
    -DSCENARIO=${PROJECT_SOURCE_DIR}/scenarios/mega6/heavy_pick.yaml -DCONTROLLER=hybrid
    -DREPORT=${CMAKE_CURRENT_BINARY_DIR}/hil_run_device_hybrid_heavy.json
    -P ${PROJECT_SOURCE_DIR}/tests/cli/hil_run_device.cmake)
  set_tests_properties(hil.run_device_hybrid_heavy PROPERTIES LABELS "firmware;hil" TIMEOUT 120 RUN_SERIAL TRUE
    PASS_REGULAR_EXPRESSION "run: PASS" FAIL_REGULAR_EXPRESSION "CMake Error")
  add_test(NAME hil.calibrate COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
    -DWORK=${CMAKE_CURRENT_BINARY_DIR}/hil_calibrate -P ${PROJECT_SOURCE_DIR}/tests/cli/hil_calibrate.cmake)
  set_tests_properties(hil.calibrate PROPERTIES LABELS "firmware;hil" TIMEOUT 90 RUN_SERIAL TRUE
    PASS_REGULAR_EXPRESSION "fits within tolerance" FAIL_REGULAR_EXPRESSION "CMake Error")
  # Issue 24: `armkit calibrate --hil` on a drawn unit, its JSON's errors before and after.
  add_test(NAME hil.calibrate_unit COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
    -DROBOT=${PROJECT_SOURCE_DIR}/robots/mega6/mega6.urdf
    -DFIRMWARE=${PROJECT_BINARY_DIR}/firmware/armkit_mega.elf
    -DJSON=${CMAKE_CURRENT_BINARY_DIR}/hil_calibrate_unit.json
    -P ${PROJECT_SOURCE_DIR}/tests/cli/hil_calibrate_unit.cmake)
  set_tests_properties(hil.calibrate_unit PROPERTIES LABELS "firmware;hil" TIMEOUT 240 RUN_SERIAL TRUE
    PASS_REGULAR_EXPRESSION "calibrate --hil: PASS;skipped:" SKIP_REGULAR_EXPRESSION "skipped:"
    FAIL_REGULAR_EXPRESSION "CMake Error")
  add_test(NAME hil.link_bench_port COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
    -DWORK=${CMAKE_CURRENT_BINARY_DIR}/hil_link_port -P ${PROJECT_SOURCE_DIR}/tests/cli/hil_link_bench.cmake)
  set_tests_properties(hil.link_bench_port PROPERTIES LABELS "bench;firmware;hil" TIMEOUT 90 RUN_SERIAL TRUE
    PASS_REGULAR_EXPRESSION "link-bench on the pty" FAIL_REGULAR_EXPRESSION "CMake Error")
endif()
add_test(NAME cli.execute_serial_missing_port_exit_2 COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
  -DARGS=run\;${PROJECT_SOURCE_DIR}/scenarios/mega6/pick_place.yaml\;--driver\;serial\;--port\;/nonexistent/ttyACM7
  -DEXPECT_RC=2 -DEXPECT_TEXT=ttyACM7 -P ${PROJECT_SOURCE_DIR}/tests/cli/expect.cmake)
set_tests_properties(cli.execute_serial_missing_port_exit_2 PROPERTIES LABELS "cli;files")

file(GLOB mega6_scenarios ${PROJECT_SOURCE_DIR}/scenarios/mega6/*.yaml)
foreach(f IN LISTS mega6_scenarios)
  get_filename_component(n ${f} NAME_WE)
  add_test(NAME cli.plan_mega6_${n} COMMAND armkit plan ${f} -o ${CMAKE_CURRENT_BINARY_DIR}/${n}.plan.json --seed 1)
  set_tests_properties(cli.plan_mega6_${n} PROPERTIES LABELS "cli;files" PASS_REGULAR_EXPRESSION "planned")
endforeach()
foreach(n ur5_pick_place panda_pick_place ur5_shelf)
  add_test(NAME cli.plan_shared_${n} COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
    -DARGS=plan\;${PROJECT_SOURCE_DIR}/scenarios/shared/${n}.yaml\;-o\;${CMAKE_CURRENT_BINARY_DIR}/${n}.plan.json
    -DEXPECT_RC=0 -DEXPECT_TEXT=planned -DREQUIRE=${ARMKIT_SHARED_DIR}/robots
    -P ${PROJECT_SOURCE_DIR}/tests/cli/expect.cmake)
  set_tests_properties(cli.plan_shared_${n} PROPERTIES LABELS "cli;shared" SKIP_REGULAR_EXPRESSION "skipped:"
    ENVIRONMENT "ARMKIT_SHARED_DIR=${ARMKIT_SHARED_DIR}")
endforeach()
# Every shipped scenario executes (issue 24): the shared robots have no servos.yaml, so the
# simulated arm uses industrial joint drives and says so; a driver that needs the servo data is
# refused before planning.
foreach(n ur5_pick_place panda_pick_place ur5_shelf)
  add_test(NAME cli.run_shared_${n} COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
    -DARGS=run\;${PROJECT_SOURCE_DIR}/scenarios/shared/${n}.yaml\;--quiet
    -DEXPECT_RC=0 "-DEXPECT_TEXT=the simulated arm has industrial joint drives" -DREQUIRE=${ARMKIT_SHARED_DIR}/robots
    -P ${PROJECT_SOURCE_DIR}/tests/cli/expect.cmake)
  set_tests_properties(cli.run_shared_${n} PROPERTIES LABELS "cli;shared" SKIP_REGULAR_EXPRESSION "skipped:"
    ENVIRONMENT "ARMKIT_SHARED_DIR=${ARMKIT_SHARED_DIR}")
endforeach()
add_test(NAME cli.run_shared_serial_no_servos_exit_2 COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
  -DARGS=run\;${PROJECT_SOURCE_DIR}/scenarios/shared/ur5_pick_place.yaml\;--driver\;serial\;--port\;/dev/null
  -DEXPECT_RC=2 "-DEXPECT_TEXT=no servos.yaml beside it; the serial driver needs the servo data"
  -DREQUIRE=${ARMKIT_SHARED_DIR}/robots -P ${PROJECT_SOURCE_DIR}/tests/cli/expect.cmake)
set_tests_properties(cli.run_shared_serial_no_servos_exit_2 PROPERTIES LABELS "cli;shared"
  SKIP_REGULAR_EXPRESSION "skipped:" ENVIRONMENT "ARMKIT_SHARED_DIR=${ARMKIT_SHARED_DIR}")
# Bad scenarios (issue 31): `plan` runs the checks of `plan --check` first, with the same message
# at the same line and exit 2.
set(BAD_SCENARIOS ${PROJECT_SOURCE_DIR}/tests/data/scenarios)
armkit_cli_cases(0
    "plan_check_cube_in_wall_exit_2|2|cube_in_wall.yaml:10:5: object 'cube_red' intersects scene object 'wall'|plan;${BAD_SCENARIOS}/cube_in_wall.yaml;--check"
    "plan_cube_in_wall_exit_2|2|cube_in_wall.yaml:10:5: object 'cube_red' intersects scene object 'wall'|plan;${BAD_SCENARIOS}/cube_in_wall.yaml;-o;${CMAKE_CURRENT_BINARY_DIR}/cube_in_wall.plan.json"
    "plan_place_in_wall_exit_2|2|place_in_wall.yaml:12:29: placing 'cube_red' here puts it inside|plan;${BAD_SCENARIOS}/place_in_wall.yaml;-o;${CMAKE_CURRENT_BINARY_DIR}/place_in_wall.plan.json"
    "plan_place_out_of_reach_exit_2|2|place_out_of_reach.yaml:11:29: the place pose of 'cube_red' is out of reach|plan;${BAD_SCENARIOS}/place_out_of_reach.yaml;-o;${CMAKE_CURRENT_BINARY_DIR}/place_out_of_reach.plan.json"
    "plan_bad_touch_link_exit_2|2|bad_touch_link.yaml:12:9: tool.gripper.touch_links: 'palm_link_typo'|plan;${BAD_SCENARIOS}/bad_touch_link.yaml;-o;${CMAKE_CURRENT_BINARY_DIR}/bad_touch_link.plan.json"
    "plan_unclosed_brace_exit_2|2|unclosed_brace.yaml:9:5: this '{' is not closed|plan;${BAD_SCENARIOS}/unclosed_brace.yaml;-o;${CMAKE_CURRENT_BINARY_DIR}/unclosed_brace.plan.json"
    "plan_warnings|0|looks like degrees|plan;${BAD_SCENARIOS}/warnings.yaml;-o;${CMAKE_CURRENT_BINARY_DIR}/warnings.plan.json"
    "plan_help_planners_exit_codes|0|Exit codes: 0 planned|plan;--help")
add_test(NAME cli.plan_check_bad_exit_2 COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
  -DARGS=plan\;${PROJECT_SOURCE_DIR}/tests/data/bad_scenario.yaml\;--check -DEXPECT_RC=2
  -DEXPECT_TEXT=bad_scenario.yaml:8:50 -P ${PROJECT_SOURCE_DIR}/tests/cli/expect.cmake)
set_tests_properties(cli.plan_check_bad_exit_2 PROPERTIES LABELS "cli;files")
add_test(NAME cli.ik_bench_tracks COMMAND armkit ik-bench --urdf mega6 --base base_link --tip tool0
  --samples 100 --quiet --solvers armkit --seed-mode tracking --tolerance 1e-3 --rot-tolerance 1e-2
  --threads 2 --budget-sweep)
set_tests_properties(cli.ik_bench_tracks PROPERTIES LABELS "cli;files"
  PASS_REGULAR_EXPRESSION "thread scaling \\(armkit\\): 1: [0-9]+/s 2: [0-9]+/s")
# The tracking track (issue 29): on an arm the analytic solver covers, every path is followed
# without a failure or a branch change and no step moves a joint by 0.1 rad or more.
add_test(NAME cli.ik_bench_tracking_mega6 COMMAND armkit ik-bench --urdf mega6 --base base_link
  --tip tool0 --track tracking --paths 4 --solvers armkit --quiet)
set_tests_properties(cli.ik_bench_tracking_mega6 PROPERTIES LABELS "cli;files"
  PASS_REGULAR_EXPRESSION "armkit +all +20 +[0-9]+ +0 +0 +0\\.0[0-9]+ +0\\.0[0-9]+ +20 ")
# The two branch-change rules apart: on mega6, lm takes one step below 0.05 rad that is more than
# 0.02 rad from the damped minimum-norm continuation (a branch change by the first rule) while the
# joint segment between its answers keeps the tool on the path (none by the chord rule). Which
# way lm goes at that step is a near tie that the build decides: the sanitizer build (clang -O1)
# stays within 0.02 rad of the continuation there, so the test carries the bench label, which
# that job leaves out.
add_test(NAME cli.ik_bench_tracking_chord_rule COMMAND armkit ik-bench --urdf mega6 --base base_link
  --tip tool0 --track tracking --paths 4 --solvers lm --quiet)
set_tests_properties(cli.ik_bench_tracking_chord_rule PROPERTIES LABELS "cli;files;bench"
  PASS_REGULAR_EXPRESSION "lm +all +20 +[0-9]+ +0 +1 +0\\.0[0-9]+ +0\\.0[0-9]+ +19 +[0-9.]+ +0 +20")
# A path that is not clean reports its worst step: the Jacobian transpose misses the first query
# of the first path within 1 ms, while the local solve from the seed reaches it (so a solution
# near the seed exists: not a dead end).
add_test(NAME cli.ik_bench_tracking_misses COMMAND armkit ik-bench --urdf mega6 --base base_link
  --tip tool0 --track tracking --paths 1 --budget-ms 1 --solvers jt --quiet)
set_tests_properties(cli.ik_bench_tracking_misses PROPERTIES LABELS "cli;files"
  PASS_REGULAR_EXPRESSION "miss jt joint path 0 step 1: failure \\(attempts [0-9]+\\); seed: joint [0-9] [0-9.e-]+ from its limit, witness [0-9.]+ rad away; local solve reaches, residual [0-9.e+-]+, step [0-9.]+ rad; a solution found [0-9.]+ rad from the seed.*jt: 0 of 1 paths not clean are dead ends")
# A dead end: on the xArm6 the first joint path's answers leave the witness continuously at a
# near-singular pose; 55 steps later the pose has no solution within 0.1 rad of the last answer.
add_test(NAME cli.ik_bench_tracking_dead_end COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
  -DARGS=ik-bench\;--urdf\;${ARMKIT_SHARED_DIR}/robots/xarm6_pybullet/xarm6_robot.urdf\;--base\;world\;--tip\;link6\;--track\;tracking\;--paths\;1\;--solvers\;armkit\;--quiet
  -DEXPECT_RC=0 -DEXPECT_TEXT=armkit:\ 1\ of\ 1\ paths\ not\ clean\ are\ dead\ ends
  -DREQUIRE=${ARMKIT_SHARED_DIR}/robots/xarm6_pybullet/xarm6_robot.urdf
  -P ${PROJECT_SOURCE_DIR}/tests/cli/expect.cmake)
set_tests_properties(cli.ik_bench_tracking_dead_end PROPERTIES LABELS "cli;shared"
  SKIP_REGULAR_EXPRESSION "skipped:")
# The completeness track: no solution that independent numerical runs find is missing.
add_test(NAME cli.ik_bench_completeness_mega6 COMMAND armkit ik-bench --urdf mega6 --base base_link
  --tip tool0 --track completeness --poses 3 --restarts 100 --quiet)
set_tests_properties(cli.ik_bench_completeness_mega6 PROPERTIES LABELS "cli;files"
  PASS_REGULAR_EXPRESSION "truth among them 3/3.*missing from search: 0")
# The same on a 6R arm with no parallel and no intersecting axes: search falls back to general_6r.
add_test(NAME cli.ik_bench_completeness_general6r COMMAND armkit ik-bench
  --urdf ${PROJECT_SOURCE_DIR}/bench/data/general6r.yaml --base base_link --tip flange
  --track completeness --poses 3 --restarts 100 --quiet)
set_tests_properties(cli.ik_bench_completeness_general6r PROPERTIES LABELS "cli;files"
  PASS_REGULAR_EXPRESSION "general_6r: .*truth among them 3/3.*missing from general_6r: 0")
# The collision-aware track: a UR5 on the shipped table scene, every target collision-free.
add_test(NAME bench.ik_scene_ur5_table COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
  -DARGS=ik-bench\;--urdf\;${ARMKIT_SHARED_DIR}/robots/ur5/ur5.urdf\;--scene\;${PROJECT_SOURCE_DIR}/bench/data/ur5_table_scene.yaml\;--samples\;100\;--solvers\;armkit,lm\;--budget-ms\;50\;--quiet
  -DEXPECT_RC=0 "-DEXPECT_TEXT=armkit       100.00%" -DREQUIRE=${ARMKIT_SHARED_DIR}/robots/ur5
  -P ${PROJECT_SOURCE_DIR}/tests/cli/expect.cmake)
set_tests_properties(bench.ik_scene_ur5_table PROPERTIES LABELS "bench;shared"
  SKIP_REGULAR_EXPRESSION "skipped:")
add_test(NAME cli.ik_mega6 COMMAND armkit ik mega6 --xyz 0.3,0.05,0.2 --json)
set_tests_properties(cli.ik_mega6 PROPERTIES LABELS "cli;files" PASS_REGULAR_EXPRESSION "\"solved\"")

set_tests_properties(cli.bad_file_exit_2 cli.fk_wrong_count_exit_2 cli.unknown_option_exit_2
  PROPERTIES LABELS cli)

# The mega6 files in the repository are what the generator makes from their sources.
add_test(NAME files.mega6_generated_files_current
  COMMAND ${CMAKE_COMMAND} -DGEN=$<TARGET_FILE:armkit_mega6gen> -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/mega6gen_check -P ${PROJECT_SOURCE_DIR}/tests/cli/mega6_current.cmake)
set_tests_properties(files.mega6_generated_files_current PROPERTIES LABELS files)

# find_package(armkit) from an installed tree works for a consumer project.
add_test(NAME export.find_package
  COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR} -DSRC=${PROJECT_SOURCE_DIR}
          -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cmake_export -DGENERATOR=${CMAKE_GENERATOR}
          -P ${PROJECT_SOURCE_DIR}/tests/cmake_export/run.cmake)
set_tests_properties(export.find_package PROPERTIES LABELS export TIMEOUT 300)

add_subdirectory(trajectory)
# armkit's pages in headless chromium (label browser).
add_subdirectory(browser)

# Every public header compiles alone, and twice in a row (label unit); a compile-time check, so
# not repeated in the sanitizer builds.
if(NOT ARMKIT_SANITIZER)
  add_subdirectory(headers)
endif()

# The IK plugin loader's checks, against tiny plugins: one without the entry (in C: plugin.h is
# plain C), one with a wrong ABI version, one with 3 joints, one that fits mega6 (6 joints).
enable_language(C)
add_library(test_ik_plugin_no_entry MODULE ik_plugin/no_entry.c)
target_include_directories(test_ik_plugin_no_entry PRIVATE ${PROJECT_SOURCE_DIR}/include)
foreach(variant IN ITEMS "abi_99;99;6" "3_joints;1;3" "6_joints;1;6")
  list(GET variant 0 suffix)
  list(GET variant 1 abi)
  list(GET variant 2 joints)
  add_library(test_ik_plugin_${suffix} MODULE ik_plugin/fake_plugin.cpp)
  target_include_directories(test_ik_plugin_${suffix} PRIVATE ${PROJECT_SOURCE_DIR}/include)
  target_compile_definitions(test_ik_plugin_${suffix} PRIVATE FAKE_ABI_VERSION=${abi}
                             FAKE_JOINTS=${joints})
  armkit_warnings(test_ik_plugin_${suffix})
endforeach()
armkit_test(armkit_ik_plugin_tests
  SOURCES ik_plugin/ik_plugin_test.cpp
  LABELS unit
  LIBS armkit_bench armkit::ik)
target_compile_definitions(armkit_ik_plugin_tests PRIVATE
  IK_PLUGIN_NO_ENTRY="$<TARGET_FILE:test_ik_plugin_no_entry>"
  IK_PLUGIN_ABI_99="$<TARGET_FILE:test_ik_plugin_abi_99>"
  IK_PLUGIN_3_JOINTS="$<TARGET_FILE:test_ik_plugin_3_joints>"
  IK_PLUGIN_6_JOINTS="$<TARGET_FILE:test_ik_plugin_6_joints>")
add_dependencies(armkit_ik_plugin_tests test_ik_plugin_no_entry test_ik_plugin_abi_99
                 test_ik_plugin_3_joints test_ik_plugin_6_joints)

# IK, collision and planning from several threads (files: the shipped mega6); scripts/dev.sh
# also builds and runs it with ThreadSanitizer.
find_package(Threads REQUIRED)
armkit_test(armkit_threads_tests
  SOURCES unit/threads_test.cpp
  LABELS "files;threads"
  LIBS armkit::planning armkit::ik Threads::Threads)

# Soak runs (armkit soak): the return path and the report; a short soak on the simulated arm.
armkit_test(armkit_soak_tests
  SOURCES control/soak_test.cpp control/link_loss_test.cpp
  LABELS files
  LIBS armkit::execution nlohmann_json::nlohmann_json)
add_test(NAME cli.soak_mega6_short COMMAND armkit soak ${PROJECT_SOURCE_DIR}/scenarios/mega6/pick_place.yaml
  --cycles 3 --quiet --json ${CMAKE_CURRENT_BINARY_DIR}/soak_short.json)
set_tests_properties(cli.soak_mega6_short PROPERTIES LABELS "cli;files"
  PASS_REGULAR_EXPRESSION "3 cycles on the sim, 0 failed")
armkit_cli_cases(0
    "soak_zero_cycles_exit_2|2|--cycles: must be in [1, 100000], got 0|soak;${PICK_PLACE};--cycles;0"
    "soak_serial_driver_exit_2|2|soak --driver: 'serial': expected sim or hil|soak;${PICK_PLACE};--driver;serial")
