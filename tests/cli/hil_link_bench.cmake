# `armkit link-bench --port` in real time against `armkit hil`'s pty (the way it runs against a
# board): it must finish, write its JSON, accept no corrupted frame and see the hold.
include(${CMAKE_CURRENT_LIST_DIR}/hil_pty.cmake)
hil_start(pid)
execute_process(COMMAND ${ARMKIT} link-bench --port ${WORK}/pty --quick --json ${WORK}/link.json
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
hil_stop(${pid})
message("${out}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "link-bench --port failed (${rc})")
endif()
file(READ ${WORK}/link.json j)
string(JSON bad GET "${j}" corrupted_accepted)
string(JSON hold GET "${j}" hold_after_loss_ms)
string(JSON intact GET "${j}" frames_intact)
if(NOT bad EQUAL 0 OR intact LESS 1000 OR hold STREQUAL "null")
  message(FATAL_ERROR "corrupted accepted ${bad}, intact frames ${intact}, hold ${hold}")
endif()
message("link-bench on the pty: corrupted accepted ${bad}, hold after ${hold} ms")
