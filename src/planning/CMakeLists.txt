# OMPL_LIBRARIES also names Boost's development symlinks (libboost-serialization-dev and others),
# which libompl-dev does not install; libompl itself carries its Boost runtime dependencies.
list(GET OMPL_LIBRARIES 0 ARMKIT_OMPL_LIBRARY)
armkit_layer(planning
  SOURCES planner.cpp timed_path.cpp connect_search.cpp moveit_request.cpp
  PUBLIC armkit::collision armkit::ik armkit::trajectory
  # yaml-cpp for the MoveIt request reader, through model's private YAML helpers
  # (src/model/yaml_util.hpp, moveit_yaml.hpp, included by a relative path).
  PRIVATE ${ARMKIT_OMPL_LIBRARY} yaml-cpp
  SYSTEM_INCLUDES ${OMPL_INCLUDE_DIR})
