# firmware.joint_math_avr_run: builds tests/firmware/joint_math_avr_check.cpp for an ATmega2560 with
# the firmware's flags and runs it in simavr; passes when UART0 prints "joint math avr: PASS".
# cmake -DAVR_GXX=... -DSIMAVR=... -DSRC=<project source> -DELF=<output> -P joint_math_avr_run.cmake
execute_process(
  COMMAND ${AVR_GXX} -mmcu=atmega2560 -DF_CPU=16000000UL -std=gnu++14 -Os -Wall -Wextra -Wpedantic
          -Wshadow -Wold-style-cast -Werror -I${SRC}/include -I${SRC}/firmware/src
          ${SRC}/tests/firmware/joint_math_avr_check.cpp -o ${ELF}
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "avr-g++ failed (${rc})")
endif()
# simavr prints UART0 only with a clock frequency; it stops at sleep with interrupts disabled.
execute_process(COMMAND ${SIMAVR} -m atmega2560 -f 16000000 ${ELF}
  OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 120 RESULT_VARIABLE rc)
message("${out}${err}")
string(FIND "${out}${err}" "joint math avr: PASS" at)
if(at EQUAL -1)
  message(FATAL_ERROR "simavr run did not pass (exit ${rc})")
endif()
