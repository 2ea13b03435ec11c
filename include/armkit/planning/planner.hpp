#pragma once
/// @file
/// Joint-space motion planning: OMPL planners over an armkit `CollisionScene`. The only layer that
/// sees OMPL; none of its types appear here.
///
/// Every path returned as a success is certified: the robot and what it holds are proven apart
/// from the scene and from themselves, by more than the scene's padding, over the whole
/// continuous motion of every segment on the exact geometry (`certify_segment`,
/// certified_motion.hpp). With `PlannerSettings::certify` off it has been checked state by state
/// at no more than `PlannerSettings::resolution_rad` (∞-norm, rad or m) between checked states,
/// after simplification. A `MotionPlanner` holds scratch space: use one per thread; they may
/// share one scene, and scenes share one `CollisionModel`.
///
/// A planner is bound to one scene that its caller owns and changes between calls (adds, removes,
/// attaches or detaches objects, allows pairs), never during one: the way OMPL's `SimpleSetup`
/// is bound to a state validity checker over an environment the user keeps and edits between
/// `solve()` calls. Each call sees the scene as it is then; nothing proven in one call is trusted
/// in the next. The planner holds the scene by a non-const reference (it outlives no scene), not
/// as a `const` view of an object that others change behind it.

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "armkit/collision/collision_scene.hpp"
#include "armkit/kinematics/chain.hpp"
#include "armkit/model/srdf.hpp"

namespace armkit {

/// What a planning call came to.
enum class PlanStatus {
  kSuccess,       ///< a path, re-validated at the stated resolution
  kTimeout,       ///< no path within the time (or iteration) budget
  kInvalidStart,  ///< the start is out of limits or in collision (see `collisions`)
  kInvalidGoal,   ///< every goal is out of limits, in collision or unreachable by IK
  kInfeasible,    ///< the planner proved or reported that no path exists
};
const char* to_string(PlanStatus status);

/// The configuration entries a planner moves; the others stay at their start values.
struct PlanningGroup {
  std::string name;
  std::vector<int> positions;  ///< indices into the model's configuration vector

  /// Every position of the model.
  static PlanningGroup all(const RobotModel& model);
  /// The movable, non-mimic joints between two links.
  static PlanningGroup from_chain(const RobotModel& model, const std::string& base,
                                  const std::string& tip);
  /// An SRDF group (chains, joints, links and subgroups expanded).
  /// @throws InvalidArgument for an unknown group; ParseError for names the model lacks.
  static PlanningGroup from_srdf(const RobotModel& model, const Srdf& srdf,
                                 const std::string& name);
};

/// The finest joint step the planner's checks accept (rad or m); a smaller one is an error. At
/// this step a 2π motion already takes 62 832 checks.
inline constexpr double kMinResolution = 1e-4;

/// How to plan.
struct PlannerSettings {
  /// "armkit" (the default configuration: a direct connection first, then armkit's own
  /// RRT-Connect, which extends its smaller tree and gives dynamic domains to nodes at obstacles,
  /// with coarse edge checks and restarts; shortcutting; a fine re-check), or an OMPL planner by
  /// name: see `planner_names()`.
  std::string planner = "armkit";
  /// Planner parameters by name: OMPL's ("range", "goal_bias", ...), or for "armkit" "range"
  /// (longest tree step, rad; default 1) and "domain_radius" (rad; default 4, 0 for none).
  /// Unknown names are an error.
  std::map<std::string, std::string> params;
  double time_limit_s = 1.0;  ///< wall-clock budget for planning and simplification (s)
  /// Largest joint step between checked states (∞-norm), at least `kMinResolution`.
  double resolution_rad = 0.01;
  /// The "armkit" configuration's edge step while searching (∞-norm); every returned path is
  /// re-checked at `resolution_rad`.
  double coarse_resolution_rad = 0.05;
  /// With a seed the run is deterministic: the search (armkit's, or OMPL's) samples from armkit's
  /// seeded generator and the run ends after `max_iterations` planner iterations instead of on
  /// wall-clock time (the time limit still applies as a safety net).
  std::optional<std::uint64_t> seed;
  std::uint64_t max_iterations = 200000;
  bool simplify = true;
  /// The "armkit" configuration's first search and its simplification check states with the
  /// sphere trees alone (`CollisionScene::in_collision_conservative`): a state whose leaves touch
  /// something is passed up without the exact test, which costs most of a colliding check. A
  /// start or goal that only the exact test calls free, and every restart of the search, use the
  /// exact check; the fine re-check always does.
  bool conservative_search = true;
  /// The final check certifies every segment of the path over its whole continuous motion
  /// (`certify_segment`, at the scene's padding) and repairs the segments it cannot certify; a
  /// path is returned only when certified. false: the final check samples the segments at
  /// `resolution_rad` (the check before certification, for comparisons); so it does with a
  /// replaced state checker (`MotionPlanner::set_state_checker`). Peer mode has no final check.
  bool certify = true;
  /// Peer mode: OMPL's own discrete motion validator at this fraction of the space's extent
  /// (MoveIt's `longest_valid_segment_fraction`, 0.005) and OMPL's path simplifier, for baselines.
  /// 0: armkit's validator at the resolutions above.
  double ompl_segment_fraction = 0.0;
};

/// Result of a planning call.
struct PlanResult {
  PlanStatus status = PlanStatus::kTimeout;
  std::vector<VecX> path;                 ///< waypoints, full model configurations (start first)
  std::string message;                    ///< why it failed, in words
  std::vector<CollisionPair> collisions;  ///< for an invalid start or goal: what touches what
  double solve_s = 0.0;                   ///< time inside the planner's solve call (s)
  double simplify_s = 0.0;                ///< time simplifying (s)
  double verify_s = 0.0;     ///< time re-checking the simplified path at the fine resolution (s)
  double total_s = 0.0;      ///< whole call (s)
  std::uint64_t checks = 0;  ///< state validity checks
  std::uint64_t iterations = 0;
  int restarts = 0;     ///< fresh starts of the armkit configuration's search
  double length = 0.0;  ///< sum of Euclidean joint-space segment lengths (rad)
  int goal_index = -1;  ///< which goal of the set was reached
  int num_valid_goals = 0;
  /// The returned path was certified over its whole continuous motion (`PlannerSettings::certify`).
  bool certified = false;
  [[nodiscard]] bool success() const { return status == PlanStatus::kSuccess; }
};

/// A pose region for the tool: a box of positions around `X_center` (half extents in the centre
/// frame, m) and a tolerance on the rotation angle from its orientation (rad).
struct PoseRegion {
  Pose X_center = Pose::Identity();
  Vec3 half_extents = Vec3::Zero();
  double rotation_tolerance = 0.0;
};

/// A straight tool motion (approach, retreat).
struct CartesianSettings {
  double step_m = 0.005;         ///< largest tool translation between IK waypoints (m)
  double step_rad = 0.05;        ///< largest tool rotation between IK waypoints (rad)
  double max_joint_jump = 0.2;   ///< largest joint change between waypoints (∞-norm, rad or m)
  double resolution_rad = 0.01;  ///< collision checks between waypoints (∞-norm)
  double ik_tolerance_m = 1e-5;  ///< IK position tolerance (m); rotation: the same in rad
  /// Every step between waypoints is also certified over its whole continuous motion
  /// (`certify_segment`); a step that cannot be certified stops the motion like a collision.
  bool certify = true;
};

/// Result of a straight tool motion.
struct CartesianResult {
  PlanStatus status = PlanStatus::kInfeasible;
  std::vector<VecX> path;  ///< full model configurations, start first (up to the failure)
  double fraction = 0.0;   ///< share of the line achieved, 0–1
  std::string message;
  bool certified = false;  ///< every step of `path` was certified (`CartesianSettings::certify`)
  [[nodiscard]] bool success() const { return status == PlanStatus::kSuccess; }
};

/// Plans for one group in one scene.
class MotionPlanner {
 public:
  /// Plans in `scene`, which must outlive the planner (see the file comment). An empty group is
  /// every position of the model. @throws InvalidArgument for a group index out of range.
  explicit MotionPlanner(CollisionScene& scene, PlanningGroup group = {});
  ~MotionPlanner();
  MotionPlanner(const MotionPlanner&) = delete;
  MotionPlanner& operator=(const MotionPlanner&) = delete;

  /// Plans from `start` to any of `goals` (full model configurations; only the group's entries of
  /// a goal are used). @throws InvalidArgument for wrong sizes, NaN, an unknown planner or
  /// parameter.
  PlanResult plan(const VecX& start, const std::vector<VecX>& goals,
                  const PlannerSettings& settings = {});
  /// Plans to a tool pose X_WT (chain base frame): up to `max_ik_solutions` IK solutions, each
  /// checked, form the goal set.
  PlanResult plan_to_pose(const VecX& start, const KinematicChainPtr& chain, const Pose& X_WT,
                          const PlannerSettings& settings = {}, int max_ik_solutions = 8);
  /// Plans to any pose in a region: poses are sampled in it and solved by IK into a goal set.
  PlanResult plan_to_region(const VecX& start, const KinematicChainPtr& chain,
                            const PoseRegion& region, const PlannerSettings& settings = {},
                            int max_goals = 8);

  /// Moves the tool along the straight line from its pose at `start` to X_WT (chain base frame),
  /// rotation interpolated by slerp: IK at each waypoint seeded by the previous solution, a joint
  /// jump above `max_joint_jump` (a branch switch or a singularity) stops the motion, and so does
  /// a collision. Status kSuccess only when the whole line is done.
  CartesianResult plan_cartesian(const VecX& start, const KinematicChainPtr& chain,
                                 const Pose& X_WT, const CartesianSettings& settings = {});

  /// True when the straight joint-space motion a→b is free at `resolution` (∞-norm) between
  /// checked states, both ends included.
  bool motion_valid(const VecX& a, const VecX& b, double resolution);
  /// Strict check of a path with exact geometry at `resolution`; on failure `first_bad` gets the
  /// index of the segment that fails.
  bool path_valid_exact(const std::vector<VecX>& path, double resolution, int* first_bad = nullptr);

  [[nodiscard]] const CollisionScene& scene() const { return *scene_; }
  [[nodiscard]] const PlanningGroup& group() const { return group_; }
  /// Replaces the scene's `in_collision` in the state and motion checks of `plan` (start, goals,
  /// search, simplification, re-check) by `valid` (true = free), for baselines that measure the
  /// planner on another checker; an empty function puts the scene's back. `path_valid_exact`
  /// keeps the scene's exact check.
  void set_state_checker(std::function<bool(const VecX&)> valid);
  /// Validity checks made by this planner so far.
  [[nodiscard]] std::uint64_t checks() const;
  /// Exact (FCL) pair tests those checks needed.
  [[nodiscard]] std::uint64_t exact_tests() const;

  struct Impl;  ///< defined in the implementation

 private:
  CollisionScene* scene_;
  PlanningGroup group_;
  std::unique_ptr<Impl> impl_;
};

/// Planner names accepted by `PlannerSettings::planner`.
std::vector<std::string> planner_names();

/// @throws InvalidArgument "unknown planner 'NAME' (known: ...)" unless `name` is one of
/// `planner_names()`.
void check_planner_name(const std::string& name);

/// "joint 'NAME' at V is outside [LO, HI]" for the first of `positions` (indices into q) outside
/// its joint's limits (1e-9 of slack); empty when all are within.
std::string limits_violation(const RobotModel& model, const VecX& q,
                             const std::vector<int>& positions);

/// Sum of Euclidean lengths of a path's segments (rad or m).
double path_length(const std::vector<VecX>& path);

/// The path with extra states so that no two consecutive ones differ by more than `step` in any
/// entry (∞-norm).
std::vector<VecX> interpolate_path(const std::vector<VecX>& path, double step);

}  // namespace armkit
