armkit_layer(task
  SOURCES scenario.cpp pick_place.cpp check.cpp
  PUBLIC armkit::planning
  PRIVATE armkit_io)
