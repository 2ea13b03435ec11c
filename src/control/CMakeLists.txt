# armkit::control (issue 7): the PID core, controllers, the trajectory executor, the servo thermal
# model and safety monitor, and the hardware interface every driver implements.
armkit_layer(control
  SOURCES hardware_interface.cpp servo_model.cpp controller.cpp executor.cpp safety.cpp
  PUBLIC armkit::plan
  PRIVATE armkit_io)
