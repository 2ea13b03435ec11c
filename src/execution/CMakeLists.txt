# armkit::execution: the rig a plan executes on (model, servos, chain, hardware, controller,
# safety monitor) built in one call, above the control layer and its drivers; the simulated arm
# works among the objects of the scenario a plan was made from (armkit::task reads it).
armkit_layer(execution
  SOURCES rig.cpp soak.cpp as_built_rig.cpp emulator_calibration.cpp
  PUBLIC armkit::control armkit::drivers
  PRIVATE armkit::sim armkit::task armkit_io)
# The emulator driver (the firmware in simavr on the simulated arm) when armkit::hil is built.
if(TARGET armkit_hil)
  target_link_libraries(armkit_execution PRIVATE armkit::hil)
  target_compile_definitions(armkit_execution PRIVATE ARMKIT_EXECUTION_WITH_HIL)
endif()
