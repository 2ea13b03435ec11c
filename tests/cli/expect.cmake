# Runs ${ARMKIT} with ${ARGS}; passes when the exit code is ${EXPECT_RC} and stderr+stdout contain
# ${EXPECT_TEXT}. With ${REQUIRE} set (shared data), reports "skipped:" when that path is absent.
# With ${TIMEOUT} set (seconds), a run that takes longer is stopped and fails the test.
if(DEFINED REQUIRE AND NOT EXISTS "${REQUIRE}")
  message("skipped: ${REQUIRE} not found")
  return()
endif()
set(limit)
if(DEFINED TIMEOUT)
  set(limit TIMEOUT ${TIMEOUT})
endif()
execute_process(COMMAND ${ARMKIT} ${ARGS} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err
  ${limit})
if(NOT rc EQUAL EXPECT_RC)
  message(FATAL_ERROR "exit code ${rc}, expected ${EXPECT_RC}\nstdout: ${out}\nstderr: ${err}")
endif()
string(FIND "${out}${err}" "${EXPECT_TEXT}" pos)
if(pos EQUAL -1)
  message(FATAL_ERROR "output lacks '${EXPECT_TEXT}'\nstdout: ${out}\nstderr: ${err}")
endif()
message(STATUS "ok: exit ${rc}, output: ${err}")
