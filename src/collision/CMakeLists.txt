armkit_layer(collision
  SOURCES collision_world.cpp mesh_data.cpp acm.cpp fcl_baseline.cpp
  PUBLIC armkit::kinematics
  PRIVATE fcl assimp::assimp armkit_io)
