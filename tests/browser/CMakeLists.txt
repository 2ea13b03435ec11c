# Browser tests (label `browser`): armkit's pages in Debian's headless chromium, driven by
# playwright-core from web/node_modules. Screenshots and measurements stay in this folder
# (NAME.png, NAME.end.png, NAME.json). Skipped with the reason when chromium or node is missing.
find_program(ARMKIT_CHROMIUM NAMES chromium chromium-browser)
find_program(ARMKIT_NODE node)
set(out ${CMAKE_CURRENT_BINARY_DIR})
function(armkit_browser_test name max_mb)
  add_test(NAME browser.${name} COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
    -DNODE=${ARMKIT_NODE} -DCHROMIUM=${ARMKIT_CHROMIUM} -DWEB=${PROJECT_SOURCE_DIR}/web
    -DOUT=${out} -DNAME=${name} -DMAX_MB=${max_mb} ${ARGN}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run.cmake)
  set_tests_properties(browser.${name} PROPERTIES LABELS browser SKIP_REGULAR_EXPRESSION "skipped:"
    TIMEOUT 600 RUN_SERIAL ON)
endfunction()
set(s ${PROJECT_SOURCE_DIR}/scenarios)
# The main scenario executed on the simulated arm: the execution's plots too.
armkit_browser_test(view_mega6_executed 5 -DSCENARIO=${s}/mega6/pick_place.yaml -DEXECUTE=1)
# A 30 s mega6 plan (the main scenario at lower limits): the page stays under 5 MB.
armkit_browser_test(view_mega6_30s 5 -DSCENARIO=${s}/mega6/pick_place.yaml -DSLOW=1)
# A scene with meshes (shelf.stl).
armkit_browser_test(view_mega6_shelf 5 -DSCENARIO=${s}/mega6/shelf.yaml)
# Public robots with Collada visuals and STL collision meshes, from the shared data.
armkit_browser_test(view_ur5 15 -DSCENARIO=${s}/shared/ur5_pick_place.yaml -DSHARED=${ARMKIT_SHARED_DIR})
armkit_browser_test(view_panda 15 -DSCENARIO=${s}/shared/panda_pick_place.yaml -DSHARED=${ARMKIT_SHARED_DIR})
set_tests_properties(browser.view_ur5 browser.view_panda PROPERTIES LABELS "browser;shared")
# control-bench's figures page (quick mode), drawn by the same script.
armkit_browser_test(control_bench 5 -DFIGURES=1)

# `armkit view`'s refusals (label cli): the page never replaces an input, --log needs its report,
# a bad plan names file and line, and a missing script says what is missing (exit 2 each).
set(expect ${PROJECT_SOURCE_DIR}/tests/cli/expect.cmake)
set(bad_plan ${PROJECT_SOURCE_DIR}/tests/data/bad_plan.json)
add_test(NAME cli.view_output_is_input_exit_2 COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
  -DARGS=view\;${bad_plan}\;-o\;${bad_plan} -DEXPECT_RC=2 -DEXPECT_TEXT=is\ also\ an\ input -P ${expect})
add_test(NAME cli.view_log_without_report_exit_2 COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
  -DARGS=view\;${bad_plan}\;--log\;${bad_plan}\;-o\;${out}/never.html -DEXPECT_RC=2
  -DEXPECT_TEXT=--log\ needs\ --execution -P ${expect})
add_test(NAME cli.view_bad_plan_exit_2 COMMAND ${CMAKE_COMMAND} -DARMKIT=$<TARGET_FILE:armkit>
  -DARGS=view\;${bad_plan}\;-o\;${out}/never.html -DEXPECT_RC=2 -DEXPECT_TEXT=bad_plan.json
  -P ${expect})
# A good plan for the missing-script case (a bad one is said first).
add_test(NAME cli.view_fixture_plan COMMAND armkit plan
  ${PROJECT_SOURCE_DIR}/scenarios/mega6/pick_place.yaml -o ${out}/view_fixture.plan.json --seed 1)
set_tests_properties(cli.view_fixture_plan PROPERTIES FIXTURES_SETUP view_fixture_plan LABELS cli)
add_test(NAME cli.view_missing_script_exit_2 COMMAND ${CMAKE_COMMAND}
  -DARMKIT=${CMAKE_COMMAND}\;-E\;env\;ARMKIT_VIEW_SCRIPT=${out}/no-such-script.js\;$<TARGET_FILE:armkit>
  -DARGS=view\;${out}/view_fixture.plan.json\;-o\;${out}/never.html -DEXPECT_RC=2 -DEXPECT_TEXT=no\ viewer\ script
  -P ${expect})
set_tests_properties(cli.view_output_is_input_exit_2 cli.view_log_without_report_exit_2
  cli.view_bad_plan_exit_2 cli.view_missing_script_exit_2 PROPERTIES LABELS cli)
set_tests_properties(cli.view_missing_script_exit_2 PROPERTIES FIXTURES_REQUIRED view_fixture_plan)
