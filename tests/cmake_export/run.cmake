# Installs the build tree into a scratch prefix, then configures, builds and runs the consumer:
# the kinematics check, and example 04 planning and executing the installed pick-and-place
# scenario on the simulated arm.
file(REMOVE_RECURSE ${WORK})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD} --prefix ${WORK}/prefix
                RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "install failed")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SRC}/tests/cmake_export -B ${WORK}/build -G ${GENERATOR}
                -DCMAKE_PREFIX_PATH=${WORK}/prefix -DCMAKE_BUILD_TYPE=Release RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "consumer configure failed")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK}/build RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "consumer build failed")
endif()
execute_process(COMMAND ${WORK}/build/consumer RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "consumer ran but computed the wrong TCP")
endif()
# The installed data (share/armkit: robots, meshes, scenarios). An installed armkit looks there
# by itself when it is installed where it was configured to be (CMAKE_INSTALL_PREFIX); this
# prefix is a scratch one, and the libraries prefer the source tree while it exists, so
# ARMKIT_DATA_DIR points them at the installed copy: the run uses no file of the source tree.
set(data ${WORK}/prefix/share/armkit)
execute_process(COMMAND ${CMAKE_COMMAND} -E env ARMKIT_DATA_DIR=${data}
                ${WORK}/build/pick_place_sim ${data}/scenarios/mega6/pick_place.yaml
                WORKING_DIRECTORY ${WORK} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "example 04 built against the installed armkit failed (exit ${rc})")
endif()
