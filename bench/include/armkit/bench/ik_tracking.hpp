#pragma once
/// @file
/// `ik-bench --track tracking`: continuous paths, each query seeded by the previous answer, the
/// way an arm follows a Cartesian path. Every path is reachable and admits a continuous solution
/// by construction: it comes with a *witness*, a joint path through all its poses whose steps are
/// at most `IkTrackingSettings::witness_step` (∞-norm). Five families:
///   - `joint`: the FK of a straight joint-space segment (the witness is the segment itself);
///   - `joint_singular`: the same through a near-singular configuration (one joint moved to where
///     the manipulability along it is smallest, the segment crossing that point);
///   - `line`: a Cartesian straight line at a fixed orientation;
///   - `arc`: a Cartesian circular arc, the orientation turning with it (a valve, a wipe);
///   - `line_singular`: a Cartesian line starting at a near-singular configuration.
/// The Cartesian families' witnesses come from a continuation (damped Newton steps from the last
/// witness point over sub-steps of the path); a Cartesian path ends where its witness would leave
/// the limits, fail to converge or need a larger step, so what remains admits a continuous
/// solution.
///
/// Per solver: the per-step joint jump |q_k − q_{k−1}|∞ (q_{k−1} the last answer), its worst
/// and p99, failures (the answer fails the independent FK check; the next query keeps the last
/// good seed), and branch changes: a step whose jump exceeds 0.02 rad while the answer is more
/// than 0.02 rad (∞-norm) away from where continuing from q_{k−1} along the path leads (the same
/// continuation as the witness'); where that continuation fails, a jump above `jump_target`.
///
/// Beside it, a second count by the *chord rule*: a step whose jump exceeds 0.02 rad is a branch
/// change when the straight joint segment from q_{k−1} to q_k takes the tool more than `step_m`
/// or 0.05 rad away from the pose interpolation between the two targets at one of 15 points
/// along it. Why both: the first rule measures the distance to one particular continuation, the
/// damped minimum-norm one. Near a singular configuration (and along the self-motion of a
/// redundant arm) a pose has a continuum of nearby solutions and several continuations part
/// there, so a continuous step of 0.021–0.07 rad on another of them counts as a branch change;
/// and a deliberate self-motion of a redundant arm counts too. The chord rule asks what a branch
/// change means for the arm: whether moving between the two answers keeps the tool on the path.
/// A flip to another branch (elbow, wrist, a different part of the self-motion) moves the tool
/// off the path, since the answers are far apart in joint space with the tool at the same pose
/// only at the ends. Both counts are reported, and clean paths by each; the jump target applies
/// to both alike.

#include <string>
#include <vector>

#include "armkit/bench/ik_bench.hpp"

namespace armkit::bench {

/// What the tracking track generates and measures (the robot, solvers, budget, tolerance and seed
/// come from `IkBenchSettings`).
struct IkTrackingSettings {
  int paths = 20;              ///< paths per family
  int points = 100;            ///< poses per path (at most: a Cartesian path may end earlier)
  int min_points = 20;         ///< shorter Cartesian paths are dropped and drawn again
  double step_m = 0.005;       ///< Cartesian step along lines and arcs (m)
  double joint_step = 0.01;    ///< step of the joint-space families (rad, ∞-norm)
  double witness_step = 0.05;  ///< largest step of a witness (rad, ∞-norm)
  double jump_target = 0.1;    ///< the target: worst per-step jump (rad)
};

/// One family's share of a solver's row.
struct IkTrackingFamily {
  std::string family;
  int paths = 0, steps = 0, failures = 0, branch_changes = 0;
  double worst_jump = 0.0;       ///< rad, ∞-norm
  double p99_jump = 0.0;         ///< rad
  int clean_paths = 0;           ///< no failure, no branch change, every jump ≤ jump_target
  int chord_branch_changes = 0;  ///< branch changes by the chord rule
  int chord_clean_paths = 0;     ///< clean paths with branch changes by the chord rule
  int dead_ends = 0;             ///< paths not clean whose worst step is a dead end (see below)
};

/// What happened at the worst step of a path that was not clean: where the jump (or the failure)
/// was, the joint that moved most, how close it was to a limit, and whether a local solve from the
/// seed (damped Newton continuation, no restart) would have reached the pose within the limits.
struct IkTrackingMiss {
  std::string family;
  int path = 0;                 ///< index among all generated paths
  int step = 0;                 ///< query index along the path (1 = the first query)
  bool failure = false;         ///< no accepted answer at this step (else: the largest jump)
  double jump = 0.0;            ///< rad, ∞-norm (0 for a failure)
  int joint = -1;               ///< the joint that moved most (-1 for a failure)
  double seed_limit = 0.0;      ///< distance of that joint to its nearer limit at the seed
  double answer_limit = 0.0;    ///< the same at the answer (0 for a failure)
  int nearest_joint = 0;        ///< the joint nearest to a limit at the seed
  double nearest_limit = 0.0;   ///< its distance to that limit (rad or m)
  double witness_jump = 0.0;    ///< ∞-norm from the seed to the witness at this step (rad): a
                                ///< small value means a close solution existed
  int attempts = 0;             ///< starts the solver used (1: the seed's descent sufficed)
  bool local_reached = false;   ///< the continuation from the seed met the pose within limits
  double local_residual = 0.0;  ///< its pose error, ∞-norm (m, rad)
  double local_jump = 0.0;      ///< its step, ∞-norm (rad)
  /// Whether the pose at this step has any solution within `jump_target` (∞-norm) of the seed:
  /// damped Newton descents held in that box around the seed, from the seed, the local solve's
  /// end and 64 random points in the box. False: no such solution was found, so no solver
  /// seeded there could have stepped within the target.
  bool near_solution = false;
  /// The nearest solution found in that box, the answer included when within the target (rad,
  /// ∞-norm; +inf: none). The descents find solutions, they do not minimize the distance.
  double near_jump = 0.0;
  int chord_before = 0;  ///< branch changes by the chord rule on this path before this step
  /// A dead end: no solution within the target near the seed, and no branch change by the chord
  /// rule before this step: the answers moved continuously onto a part of the solution set (past
  /// a near-singular pose, along the self-motion) from which the path cannot be followed within
  /// the target. The path admits a continuous solution (its witness); the answers' history does
  /// not, and a solver that sees only the last answer cannot tell the parts apart when it enters.
  bool dead_end = false;
};

/// One solver over every path.
struct IkTrackingRow {
  std::string solver;
  int steps = 0, failures = 0, branch_changes = 0, clean_paths = 0, paths = 0;
  int chord_branch_changes = 0, chord_clean_paths = 0;  ///< by the chord rule
  int dead_ends = 0;  ///< paths not clean whose worst step is a dead end (IkTrackingMiss)
  double worst_jump = 0.0, p99_jump = 0.0, mean_jump = 0.0;  ///< rad, ∞-norm
  double mean_ms = 0.0, p99_ms = 0.0;
  std::vector<IkTrackingFamily> families;
  std::vector<IkTrackingMiss> misses;  ///< one per path that was not clean
};

/// What the tracking track measured.
struct IkTrackingResult {
  std::string robot, base, tip;
  int dof = 0;
  int paths = 0, steps = 0;       ///< generated paths, queries per solver
  double witness_worst = 0.0;     ///< largest witness step over all paths (rad)
  double min_manipulability = 0;  ///< smallest manipulability along the singular families
  std::vector<IkTrackingRow> rows;
  std::vector<std::string> skipped;
};

/// Runs the tracking track: `settings.solvers` (empty: armkit ranked by the largest joint move,
/// armkit ranked by the 2-norm as `armkit_l2rank`, lm, the analytic solver where it applies,
/// kdl_nr_jl, kdl_lma) and `settings.extra_solvers`, each query in `IkMode::kFirst` with
/// `IkSeedDistance::kLargestJointMove` (but `armkit_l2rank`).
/// @throws InvalidArgument for bad settings; FileError, ParseError for files.
IkTrackingResult run_ik_tracking(const IkBenchSettings& settings,
                                 const IkTrackingSettings& tracking);

/// The results as JSON text.
std::string ik_tracking_json(const IkBenchSettings& settings, const IkTrackingSettings& tracking,
                             const IkTrackingResult& result);
/// The results as CSV text: a row per solver and family (family "all" for the totals):
/// solver,family,paths,steps,failures,branch_changes,worst_jump_rad,p99_jump_rad,clean_paths,
/// chord_branch_changes,chord_clean_paths.
std::string ik_tracking_csv(const IkTrackingResult& result);
/// Prints the table to stdout.
void print_ik_tracking_table(const IkTrackingSettings& tracking, const IkTrackingResult& result);

}  // namespace armkit::bench
