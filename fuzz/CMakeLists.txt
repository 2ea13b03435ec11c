# libFuzzer targets, one per reader of untrusted input (fuzz/README.md). Built with clang when
# ARMKIT_FUZZ is ON (scripts/dev.sh builds them with the AddressSanitizer + UBSan suite).
#
# armkit_fuzzer(NAME LIBS ... [READERS source ...] [SEEDS glob ...]): fuzz_NAME from
# NAME_fuzz.cpp. READERS are the library sources (from the project root) that read the target's
# input: they get libFuzzer's coverage instrumentation, which guides the search. Only they do:
# the same build runs the whole suite under the sanitizers, and coverage callbacks on every
# comparison of the numerical code slow that suite down for no fuzzing gain. The
# seed corpus is the shipped files matched by SEEDS (copied into the build folder's corpus/NAME,
# where the fuzzer also keeps what it finds) and the small hand-made seeds in seeds/NAME. The
# test fuzz.NAME runs every seed and every kept crash input (regressions/NAME) once.
set(ARMKIT_FUZZ_CORPUS "${CMAKE_CURRENT_BINARY_DIR}/corpus")
set(ARMKIT_FUZZ_TARGETS "")
function(armkit_fuzzer name)
  cmake_parse_arguments(ARG "" "" "LIBS;READERS;SEEDS" ${ARGN})
  add_executable(fuzz_${name} ${name}_fuzz.cpp)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer-no-link)
  foreach(source IN LISTS ARG_READERS)
    if(NOT EXISTS "${PROJECT_SOURCE_DIR}/${source}")
      message(FATAL_ERROR "armkit_fuzzer(${name}): no reader source ${source}")
    endif()
    # The library target that compiles the source: armkit_<layer> for src/<layer>/.
    string(REGEX REPLACE "^src/([a-z_]+)/.*" "armkit_\\1" owner "${source}")
    set_source_files_properties("${PROJECT_SOURCE_DIR}/${source}" TARGET_DIRECTORY ${owner}
      PROPERTIES COMPILE_OPTIONS -fsanitize=fuzzer-no-link)
  endforeach()
  target_link_libraries(fuzz_${name} PRIVATE ${ARG_LIBS})
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  armkit_warnings(fuzz_${name})
  set(corpus "${ARMKIT_FUZZ_CORPUS}/${name}")
  file(MAKE_DIRECTORY "${corpus}")
  foreach(pattern IN LISTS ARG_SEEDS)
    file(GLOB seed_files "${PROJECT_SOURCE_DIR}/${pattern}")
    if(seed_files)
      file(COPY ${seed_files} DESTINATION "${corpus}")
    endif()
  endforeach()
  set(dirs "${corpus}")
  foreach(dir seeds regressions)
    if(IS_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/${name}")
      list(APPEND dirs "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/${name}")
    endif()
  endforeach()
  add_test(NAME fuzz.${name} COMMAND fuzz_${name} -runs=0 -rss_limit_mb=1024 -timeout=20 ${dirs})
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT 300
    WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}"
    ENVIRONMENT "LSAN_OPTIONS=suppressions=${ARMKIT_SANITIZER_DIR}/lsan.supp")
  set(ARMKIT_FUZZ_TARGETS ${ARMKIT_FUZZ_TARGETS} ${name} PARENT_SCOPE)
endfunction()

# What every reader shares: the error and text helpers, and the robot model's readers (a scenario
# loads its robot).
set(core_readers src/core/error.cpp src/core/text.cpp src/core/paths.cpp)
set(model_readers ${core_readers} src/model/urdf.cpp src/model/load_util.cpp src/model/robot_model.cpp
  src/model/srdf.cpp src/model/dh.cpp src/model/servo.cpp src/model/moveit_scene.cpp)
armkit_fuzzer(urdf LIBS armkit::model READERS ${model_readers}
  SEEDS robots/*/*.urdf tests/data/*.urdf)
armkit_fuzzer(dh LIBS armkit::model READERS ${model_readers} SEEDS robots/*/*.dh.yaml)
armkit_fuzzer(srdf LIBS armkit::model READERS ${model_readers})
armkit_fuzzer(moveit_scene LIBS armkit::model READERS ${model_readers}
  SEEDS tests/data/moveit_mega6/*/scene*.yaml tests/data/bad_scene.yaml)
armkit_fuzzer(moveit_request LIBS armkit::planning READERS ${model_readers}
  src/planning/moveit_request.cpp
  SEEDS tests/data/moveit_mega6/*/request*.yaml tests/data/moveit_mega6/*.yaml)
armkit_fuzzer(scenario LIBS armkit::task READERS ${model_readers} src/task/scenario.cpp
  src/task/scenario_yaml.cpp src/collision/mesh_data.cpp
  SEEDS scenarios/mega6/*.yaml tests/data/bad_scenario.yaml tests/data/huge_time_limit.yaml)
armkit_fuzzer(plan LIBS armkit::plan READERS ${core_readers} src/plan/plan_io.cpp src/plan/plan.cpp
  SEEDS tests/data/bad_plan.json)
armkit_fuzzer(trajectory LIBS armkit::trajectory READERS ${core_readers}
  src/trajectory/trajectory_io.cpp src/trajectory/cubic_trajectory.cpp)
armkit_fuzzer(mesh LIBS armkit::collision fcl READERS ${core_readers} src/collision/mesh_data.cpp
  SEEDS meshes/*/*.stl tests/data/junk_mesh.stl)
target_include_directories(fuzz_mesh PRIVATE ${PROJECT_SOURCE_DIR}/src/collision)
armkit_fuzzer(waypoints_csv LIBS armkit::trajectory READERS ${core_readers}
  src/trajectory/waypoints_csv.cpp SEEDS tests/data/*.csv)
armkit_fuzzer(protocol LIBS armkit::drivers READERS ${core_readers} src/drivers/protocol.cpp)

# For scripts/dev.sh: the targets' names, one per line.
file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/targets.txt" "")
foreach(t IN LISTS ARMKIT_FUZZ_TARGETS)
  file(APPEND "${CMAKE_CURRENT_BINARY_DIR}/targets.txt" "${t}\n")
endforeach()
