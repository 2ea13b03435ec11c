# The firmware.*_avr_run tests: builds one check program for an ATmega2560 with avr-g++ and runs
# it in simavr; passes when UART0 prints PASS_TEXT.
# cmake -DAVR_GXX=... -DSIMAVR=... -DSRC=<project source> -DELF=<output> -DSOURCES=a.cpp,b.cpp
#       "-DPASS_TEXT=... PASS" [-DFLAGS=-DF_CPU=16000000UL,-I...] -P avr_run.cmake
# SOURCES (relative to SRC) and FLAGS are comma-separated; the include paths SRC/include and
# SRC/tests are always given.
string(REPLACE "," ";" sources "${SOURCES}")
string(REPLACE "," ";" FLAGS "${FLAGS}")
set(files)
foreach(s IN LISTS sources)
  list(APPEND files ${SRC}/${s})
endforeach()
execute_process(
  COMMAND ${AVR_GXX} -mmcu=atmega2560 -std=gnu++14 -Os -Wall -Wextra -Wpedantic -Wshadow
          -Wold-style-cast -Werror -I${SRC}/include -I${SRC}/tests ${FLAGS} ${files} -o ${ELF}
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "avr-g++ failed (${rc})")
endif()
# simavr prints UART0 (to stderr) only with a clock frequency; it stops at sleep with interrupts
# disabled.
execute_process(COMMAND ${SIMAVR} -m atmega2560 -f 16000000 ${ELF}
  OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 120 RESULT_VARIABLE rc)
message("${out}${err}")
string(FIND "${out}${err}" "${PASS_TEXT}" at)
if(at EQUAL -1)
  message(FATAL_ERROR "simavr run did not pass (exit ${rc})")
endif()
