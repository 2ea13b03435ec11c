armkit_layer(task
  SOURCES scenario.cpp pick_place.cpp check.cpp
  PUBLIC armkit::planning armkit::plan
  PRIVATE armkit_io)
