#pragma once
/// @file
/// MoveIt planning-scene YAML, as written by MoveIt and by MotionBenchMaker
/// (`moveit_msgs/PlanningScene` serialised to YAML). Only the parts armkit uses are read; every
/// error names the file, line and column. Motion-plan requests are the planning layer's
/// (armkit/planning/moveit_request.hpp).

#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "armkit/core/error.hpp"
#include "armkit/core/types.hpp"
#include "armkit/model/robot_model.hpp"

namespace armkit {

/// One collision object of a scene. Its shapes are `Geometry` elements posed in the object frame
/// (box: full edge lengths; cylinder: (radius, length, 0), axis z; sphere: (radius, 0, 0); mesh:
/// resolved path and scale).
struct SceneObjectDescription {
  std::string id;
  Pose X_WO = Pose::Identity();  ///< object frame in the world (identity when the file has none)
  std::vector<Geometry> shapes;
  SourceLocation where;

  /// An object of one shape, for scenes built in code: `geometry` (posed in the object frame by
  /// its X_LG) on the object frame X_WO in the world, e.g.
  /// `SceneObjectDescription::single("table", Geometry::box({1.0, 0.6, 0.02}), X_WT)`.
  /// @throws InvalidArgument for an empty id or a non-finite X_WO.
  [[nodiscard]] static SceneObjectDescription single(std::string id, Geometry geometry,
                                                     const Pose& X_WO = Pose::Identity()) {
    if (id.empty()) throw InvalidArgument("SceneObjectDescription::single: empty object id");
    if (!X_WO.matrix().allFinite())
      throw InvalidArgument("SceneObjectDescription::single: object '" + id +
                            "': X_WO is not finite (NaN or inf)");
    SceneObjectDescription o;
    o.id = std::move(id);
    o.X_WO = X_WO;
    o.shapes.push_back(std::move(geometry));
    return o;
  }
};

/// A MoveIt planning scene.
struct PlanningSceneDescription {
  std::string name;
  std::string source_file;
  std::string robot_model_name;
  std::vector<SceneObjectDescription> objects;
  /// Robot state of the scene, by joint name (rad or m).
  std::map<std::string, double> joint_positions;
  /// Where each of them is named in the file.
  std::map<std::string, SourceLocation> joint_where;
  /// Pairs the scene's `allowed_collision_matrix` marks as allowed (value true), names sorted
  /// within a pair, each pair once.
  std::vector<std::pair<std::string, std::string>> allowed_pairs;
};

/// Reads a planning-scene YAML file. Handles: `world.collision_objects` with `primitives` (BOX,
/// CYLINDER, SPHERE, CONE rejected with a clear error; the type in any letter case) and
/// `primitive_poses`, `meshes` and `mesh_poses` (mesh `vertices`/`triangles` inline are not
/// supported: error), an optional object-level `pose` (newer MoveIt: shape poses are relative to
/// it; older files: shape poses are in the world), `header.frame_id` ignored, `operation` ADD or
/// absent (REMOVE/APPEND/MOVE: error), `robot_state.joint_state`, `allowed_collision_matrix`.
/// Quaternions are [x, y, z, w] (ROS order) and are normalised; a zero quaternion is an error.
/// MoveIt cylinder `dimensions` are [height, radius]; box [x, y, z]; sphere [radius].
/// @throws FileError if unreadable; ParseError (file:line:column, which field, what was expected)
/// for anything malformed: wrong dimension count, negative or zero size, NaN, unknown type,
/// mismatched `primitives`/`primitive_poses` lengths, ACM rows of the wrong length.
PlanningSceneDescription load_moveit_scene(const std::filesystem::path& file);

/// Reads planning-scene YAML text; `source_name` is used in messages; mesh resources are resolved
/// against `base_dir`.
PlanningSceneDescription load_moveit_scene_string(const std::string& yaml,
                                                  const std::string& source_name,
                                                  const std::filesystem::path& base_dir = {});

}  // namespace armkit
