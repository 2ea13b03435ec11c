# OMPL_LIBRARIES also names Boost's development symlinks (libboost-serialization-dev and others),
# which libompl-dev does not install; libompl itself carries its Boost runtime dependencies.
list(GET OMPL_LIBRARIES 0 ARMKIT_OMPL_LIBRARY)
armkit_layer(planning
  SOURCES planner.cpp problem.cpp connect_plan.cpp connect_search.cpp ompl_search.cpp simplify.cpp
          recheck.cpp ompl_connect_planner.cpp timed_path.cpp
          moveit_request.cpp
  PUBLIC armkit::collision armkit::ik armkit::trajectory
  # armkit_io: the YAML wrapper, for the MoveIt request reader.
  PRIVATE ${ARMKIT_OMPL_LIBRARY} armkit_io
  SYSTEM_INCLUDES ${OMPL_INCLUDE_DIR})
