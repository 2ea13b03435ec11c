# armkit::plan: the in-memory plan the task layer produces and execution consumes, and the one
# module that reads and writes it as the "armkit_plan" file.
armkit_layer(plan
  SOURCES plan.cpp plan_io.cpp
  PUBLIC armkit::trajectory
  PRIVATE armkit_io)
