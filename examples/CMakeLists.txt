# The examples a new user learns armkit from (README.md here). Each one is built and run by ctest
# (label `example`) from the source root, so that relative scenario paths resolve and an example
# that stops working fails the suite.
function(armkit_example name)
  cmake_parse_arguments(ARG "" "" "LINK;ARGS" ${ARGN})
  add_executable(example_${name} ${name}.cpp)
  target_link_libraries(example_${name} PRIVATE ${ARG_LINK})
  armkit_warnings(example_${name})
  add_test(NAME example.${name} COMMAND example_${name} ${ARG_ARGS}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(example.${name} PROPERTIES LABELS example)
endfunction()

armkit_example(01_fk_ik LINK armkit::armkit)
armkit_example(02_plan_around_a_box LINK armkit::armkit)
armkit_example(03_time_path_ros_yaml LINK armkit::armkit
               ARGS ${CMAKE_CURRENT_BINARY_DIR}/03_time_path_ros_yaml.yaml)
armkit_example(04_pick_place_sim LINK armkit::armkit ARGS scenarios/mega6/pick_place.yaml)
# The benchmark library is in-tree only (not installed): example 05 builds in this tree.
armkit_example(05_benchmark_your_ik LINK armkit::armkit armkit_bench)

add_test(NAME example.readme_shows_04
         COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/readme_current.cmake)
set_tests_properties(example.readme_shows_04 PROPERTIES LABELS example)

# An IK solver plugin (armkit/ik/plugin.h) built as a loadable module, measured by
# `armkit ik-bench --plugin` beside armkit's solver; the check reads the JSON: its row solved
# queries and made no wrong claim.
add_library(example_ik_plugin MODULE ik_plugin/dls_plugin.cpp)
target_link_libraries(example_ik_plugin PRIVATE armkit::armkit)
armkit_warnings(example_ik_plugin)
add_test(NAME example.ik_plugin_in_ik_bench
         COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
                 -DPLUGIN=$<TARGET_FILE:example_ik_plugin>
                 -DJSON=${CMAKE_CURRENT_BINARY_DIR}/ik_plugin_bench.json
                 -P ${PROJECT_SOURCE_DIR}/tests/ik_plugin/check_plugin_row.cmake
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(example.ik_plugin_in_ik_bench PROPERTIES LABELS example)
# The same around KDL's LMA solver (KDL is a dependency of the benchmarks already).
find_package(orocos_kdl REQUIRED)
add_library(example_kdl_ik_plugin MODULE ik_plugin/kdl_plugin.cpp)
target_include_directories(example_kdl_ik_plugin SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(example_kdl_ik_plugin PRIVATE armkit::armkit ${orocos_kdl_LIBRARIES})
armkit_warnings(example_kdl_ik_plugin)
add_test(NAME example.kdl_ik_plugin_in_ik_bench
         COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
                 -DPLUGIN=$<TARGET_FILE:example_kdl_ik_plugin> -DROW=plugin_kdl_lma
                 -DJSON=${CMAKE_CURRENT_BINARY_DIR}/kdl_ik_plugin_bench.json
                 -P ${PROJECT_SOURCE_DIR}/tests/ik_plugin/check_plugin_row.cmake
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(example.kdl_ik_plugin_in_ik_bench PROPERTIES LABELS example)
