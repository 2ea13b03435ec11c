# One browser test: makes a page with armkit (a plan, optionally executed, then `armkit view`; or
# `control-bench --html`) and checks it in headless chromium with view_test.mjs. Reports
# "skipped: <why>" when node, chromium, web/node_modules or the shared robots are missing.
# -DARMKIT -DNODE -DCHROMIUM -DWEB -DOUT -DNAME -DMAX_MB, and
#   -DSCENARIO=FILE [-DEXECUTE=1] [-DSLOW=1] [-DSHARED=DIR]   a plan page
#   -DFIGURES=1                                               the control-bench page
foreach(tool NODE CHROMIUM)
  if(NOT ${tool} OR NOT EXISTS "${${tool}}")
    string(TOLOWER ${tool} name)
    message("skipped: ${name} not found (install it: node from nodejs.org or Debian, chromium from Debian)")
    return()
  endif()
endforeach()
if(NOT EXISTS "${WEB}/node_modules/playwright-core")
  message("skipped: ${WEB}/node_modules/playwright-core missing (run `npm ci` in web/)")
  return()
endif()
file(MAKE_DIRECTORY "${OUT}")
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err
    TIMEOUT 600)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${ARGN}: exit ${rc}\n${out}\n${err}")
  endif()
  message(STATUS "${out}${err}")
endfunction()

set(page "${OUT}/${NAME}.html")
set(kind view)
if(FIGURES)
  set(kind figures)
  run("${ARMKIT}" control-bench --quick --html "${page}")
else()
  set(scenario "${SCENARIO}")
  if(DEFINED SHARED OR SLOW)
    # A copy beside the page: shared robots found in SHARED wherever the checkout is; or the
    # limits scaled down for a long (30 s) motion.
    if(DEFINED SHARED AND NOT EXISTS "${SHARED}/robots")
      message("skipped: ${SHARED}/robots not found")
      return()
    endif()
    file(READ "${SCENARIO}" text)
    if(DEFINED SHARED)
      string(REPLACE "../../../shared/" "${SHARED}/" text "${text}")
    endif()
    if(SLOW)
      string(REGEX REPLACE "limits: {[^}]*}" "limits: {velocity_scaling: 0.08, acceleration_scaling: 0.03}"
        text "${text}")
    endif()
    set(scenario "${OUT}/${NAME}.yaml")
    file(WRITE "${scenario}" "${text}")
  endif()
  set(plan "${OUT}/${NAME}.plan.json")
  if(EXECUTE)
    run("${ARMKIT}" run "${scenario}" -o "${plan}" --json "${OUT}/${NAME}.execution.json"
      --log "${OUT}/${NAME}.execution.csv" --quiet --seed 1)
    run("${ARMKIT}" view "${plan}" --execution "${OUT}/${NAME}.execution.json"
      --log "${OUT}/${NAME}.execution.csv" -o "${page}")
  else()
    run("${ARMKIT}" plan "${scenario}" -o "${plan}" --seed 1)
    run("${ARMKIT}" view "${plan}" -o "${page}")
  endif()
endif()
run("${NODE}" "${CMAKE_CURRENT_LIST_DIR}/view_test.mjs" --page "${page}" --out "${OUT}"
  --name "${NAME}" --max-mb "${MAX_MB}" --chromium "${CHROMIUM}" --web "${WEB}" --kind ${kind})
