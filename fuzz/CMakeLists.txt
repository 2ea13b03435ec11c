# libFuzzer targets, one per reader of untrusted input (fuzz/README.md). Built with clang when
# ARMKIT_FUZZ is ON (scripts/dev.sh builds them with the AddressSanitizer + UBSan suite).
#
# armkit_fuzzer(NAME LIBS ... [SEEDS glob ...]): fuzz_NAME from NAME_fuzz.cpp. The seed corpus is
# the shipped files matched by SEEDS (copied into the build folder's corpus/NAME, where the
# fuzzer also keeps what it finds) and the small hand-made seeds in seeds/NAME. The test
# fuzz.NAME runs every seed and every kept crash input (regressions/NAME) once.
set(ARMKIT_FUZZ_CORPUS "${CMAKE_CURRENT_BINARY_DIR}/corpus")
set(ARMKIT_FUZZ_TARGETS "")
function(armkit_fuzzer name)
  cmake_parse_arguments(ARG "" "" "LIBS;SEEDS" ${ARGN})
  add_executable(fuzz_${name} ${name}_fuzz.cpp)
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

armkit_fuzzer(urdf LIBS armkit::model SEEDS robots/*/*.urdf tests/data/*.urdf)
armkit_fuzzer(dh LIBS armkit::model SEEDS robots/*/*.dh.yaml)
armkit_fuzzer(srdf LIBS armkit::model)
armkit_fuzzer(moveit_scene LIBS armkit::model SEEDS tests/data/moveit_mega6/*/scene*.yaml
  tests/data/bad_scene.yaml)
armkit_fuzzer(moveit_request LIBS armkit::planning SEEDS tests/data/moveit_mega6/*/request*.yaml
  tests/data/moveit_mega6/*.yaml)
armkit_fuzzer(scenario LIBS armkit::task SEEDS scenarios/mega6/*.yaml tests/data/bad_scenario.yaml
  tests/data/huge_time_limit.yaml)
armkit_fuzzer(plan LIBS armkit::plan SEEDS tests/data/bad_plan.json)
armkit_fuzzer(trajectory LIBS armkit::trajectory)
armkit_fuzzer(mesh LIBS armkit::collision fcl SEEDS meshes/*/*.stl tests/data/junk_mesh.stl)
target_include_directories(fuzz_mesh PRIVATE ${PROJECT_SOURCE_DIR}/src/collision)
armkit_fuzzer(waypoints_csv LIBS armkit::trajectory SEEDS tests/data/*.csv)
armkit_fuzzer(protocol LIBS armkit::drivers)

# For scripts/dev.sh: the targets' names, one per line.
file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/targets.txt" "")
foreach(t IN LISTS ARMKIT_FUZZ_TARGETS)
  file(APPEND "${CMAKE_CURRENT_BINARY_DIR}/targets.txt" "${t}\n")
endforeach()
