# Included by the HIL CLI tests: hil_start(<pid-var> [ARGS...]) starts `armkit hil` in the
# background (at most 90 s) with its pty linked at ${WORK}/pty and waits for the link;
# hil_stop(<pid>) stops it. Needs ARMKIT and WORK.
function(hil_start pid_var)
  file(MAKE_DIRECTORY ${WORK})
  set(link ${WORK}/pty)
  file(REMOVE ${link})
  string(REPLACE ";" " " extra "${ARGN}")
  execute_process(COMMAND sh -c "${ARMKIT} hil --port-link ${link} ${extra} --seconds 90 > ${WORK}/hil.log 2>&1 & echo $!"
    OUTPUT_VARIABLE pid OUTPUT_STRIP_TRAILING_WHITESPACE)
  foreach(i RANGE 50)
    if(EXISTS ${link})
      break()
    endif()
    execute_process(COMMAND sleep 0.1)
  endforeach()
  if(NOT EXISTS ${link})
    execute_process(COMMAND kill ${pid})
    file(READ ${WORK}/hil.log log)
    message(FATAL_ERROR "armkit hil did not create ${link}:\n${log}")
  endif()
  set(${pid_var} ${pid} PARENT_SCOPE)
endfunction()

function(hil_stop pid)
  execute_process(COMMAND kill ${pid})
endfunction()
