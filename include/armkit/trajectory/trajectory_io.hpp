#pragma once
/// @file
/// Trajectory files. armkit's JSON file holds the joint names, the limits used, the knots
/// (time_from_start, positions, velocities, accelerations) and every segment's coefficients, and
/// reads back exactly (doubles are written with round-trip precision). Exports: a ROS
/// `trajectory_msgs/JointTrajectory` message as YAML, and CSV. Knot velocities and accelerations
/// come from the polynomials themselves, so a cubic/quintic interpolator fed the knots reproduces
/// the segments.

#include <filesystem>
#include <string>

#include "armkit/trajectory/cubic_trajectory.hpp"
#include "armkit/trajectory/time_parameterization.hpp"

namespace armkit {

/// A trajectory and the limits it was timed with, as stored in a file.
struct TrajectoryFile {
  CubicTrajectory trajectory;
  TrajectoryLimits limits;  ///< may be empty (dof 0) when the file has none
};

/// armkit's trajectory JSON text (format "armkit_trajectory", version 1).
std::string to_trajectory_json(const CubicTrajectory& trajectory, const TrajectoryLimits& limits);

/// Parses armkit's trajectory JSON; `source_name` is used in messages.
/// @throws ParseError with file:line for malformed JSON or content that is not a valid trajectory.
TrajectoryFile trajectory_from_json(const std::string& text, const std::string& source_name);

/// Writes `to_trajectory_json` to a file through a temporary beside it, so that a failed write
/// leaves the old file (or none), never a truncated one.
/// @throws FileError "FILE: cannot write (reason)" when the file cannot be written.
void write_trajectory_json(const std::filesystem::path& file, const CubicTrajectory& trajectory,
                           const TrajectoryLimits& limits);

/// Reads a trajectory JSON file. @throws FileError if unreadable, ParseError if invalid.
TrajectoryFile read_trajectory_json(const std::filesystem::path& file);

/// A `trajectory_msgs/msg/JointTrajectory` as YAML (the layout of `ros2 topic echo`), one point
/// per knot with positions, velocities and accelerations; time_from_start in sec + nanosec
/// (rounded to the nanosecond).
std::string to_joint_trajectory_yaml(const CubicTrajectory& trajectory);

/// CSV with a header `time,<j>_pos…,<j>_vel…,<j>_acc…`: one row per knot when `rate_hz` is 0,
/// otherwise samples at `rate_hz`. @throws InvalidArgument for a negative or non-finite rate.
std::string to_trajectory_csv(const CubicTrajectory& trajectory, double rate_hz = 0.0);

}  // namespace armkit
