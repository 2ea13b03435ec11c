armkit_layer(ik
  SOURCES ik_solver.cpp numeric.cpp slsqp.cpp analytic.cpp general_6r.cpp default_solver.cpp continuation.cpp
  PUBLIC armkit::kinematics
  PRIVATE NLopt::nlopt)
