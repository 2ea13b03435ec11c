# armkit::execution: the rig a plan executes on (model, servos, chain, hardware, controller,
# safety monitor) built in one call, above the control layer and its drivers.
armkit_layer(execution
  SOURCES rig.cpp
  PUBLIC armkit::control
  PRIVATE armkit::sim armkit::drivers)
