# armkit::trajectory (issue 5): timing of joint-space paths (C2 cubic splines with NLopt-optimised
# knot times, baselines, the time-optimal reference) and the trajectory file formats.
armkit_layer(trajectory
  SOURCES cubic_trajectory.cpp jerk_time_optimal.cpp knot_optimizer.cpp spline_core.cpp spline_timing.cpp time_optimal.cpp
          time_parameterization.cpp trajectory_io.cpp waypoints_csv.cpp
  PUBLIC armkit::kinematics
  PRIVATE NLopt::nlopt armkit_io)
