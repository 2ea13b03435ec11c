#pragma once
// Joint-space waypoints from a CSV file (`armkit traj-time`'s input), with the line of each.

#include <string>
#include <vector>

#include "armkit/core/types.hpp"
#include "armkit/kinematics/chain.hpp"

namespace armkit {

/// Waypoints read from a CSV file.
struct WaypointTable {
  MatX positions;                  ///< one column per waypoint (rad or m)
  std::vector<int> lines;          ///< the file line of each column
  std::vector<std::string> names;  ///< joint names from a header line, or empty
};

/// Reads `file`: one waypoint per line, comma-separated values, each cell a whole finite number
/// (spaces around it ignored); `#` lines and empty lines are skipped; a first line with no number
/// in it is taken as joint names. At most 1,000,000 waypoints of at most 64 values.
/// @throws FileError when the file cannot be read, ParseError (file:line) for a bad cell or row.
WaypointTable read_waypoints_csv(const std::string& file);

/// Checks that every waypoint has one value per joint of `chain`, within the joint's limits.
/// @throws ParseError at the waypoint's line in `file`.
void check_waypoints(const std::string& file, const WaypointTable& table,
                     const KinematicChain& chain);

}  // namespace armkit
