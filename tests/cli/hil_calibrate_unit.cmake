# `armkit calibrate --hil`: a drawn as-built unit calibrated on the firmware in the emulator; the
# JSON's joint RMS error must be over 2 deg before the calibration and under 1.5 deg after it, open
# loop and PID. Prints "skipped: ..." when the firmware is not built.
if(NOT EXISTS ${FIRMWARE})
  message("skipped: ${FIRMWARE} not built (cmake --build build --target firmware)")
  return()
endif()
execute_process(COMMAND ${ARMKIT} calibrate --hil ${ROBOT} --unit 2 --poses 2 --points 5
  --settle 0.4 --no-save --firmware ${FIRMWARE} --json ${JSON}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "calibrate --hil failed (${rc})")
endif()
file(READ ${JSON} doc)
foreach(kind open_loop pid)
  string(JSON before GET "${doc}" ${kind} before joint_rms_deg)
  string(JSON after GET "${doc}" ${kind} after joint_rms_deg)
  # if(LESS) compares the strings as real numbers.
  if(NOT before GREATER 2.0 OR NOT after LESS 1.5)
    message(FATAL_ERROR "${kind}: joint RMS ${before} -> ${after} deg (expected > 2 before, "
                        "< 1.5 after)")
  endif()
  message("${kind}: joint RMS ${before} -> ${after} deg")
endforeach()
message("calibrate --hil: PASS")
