#pragma once
/// @file
/// Forward kinematics and geometric Jacobians. Workspaces hold every buffer, so the functions here
/// allocate nothing after the workspace is built.

#include <array>
#include <cstdint>
#include <vector>

#include "armkit/kinematics/chain.hpp"

namespace armkit {

/// Frame in which a Jacobian is expressed: W, the chain's base link, or T, the tool frame.
enum class JacobianFrame { kWorld, kTool };

/// Per-thread scratch space for one chain.
struct ChainWorkspace {
  explicit ChainWorkspace(const KinematicChain& chain);
  std::vector<Mat3> R_WE;  ///< rotation of each element's moving frame in W (after its motion)
  std::vector<Vec3> p_WE;  ///< origin of each element's moving frame in W (m)
  Pose X_WT = Pose::Identity();  ///< TCP pose in W, from the last forward_kinematics call
  Mat6X J;                       ///< 6×dof Jacobian, linear rows 0–2, angular rows 3–5
  std::vector<std::array<double, 2>> cs_;  ///< scratch: cos and sin (or the offset) per element
};

/// Computes the TCP pose (and every joint frame) for configuration q into `ws`.
/// Precondition (checked, aborts): q.size() == chain.dof().
void forward_kinematics(const KinematicChain& chain, ChainWorkspace& ws,
                        const Eigen::Ref<const VecX>& q);

/// Convenience: the TCP pose X_WT for q (uses and overwrites `ws`).
Pose tcp_pose(const KinematicChain& chain, ChainWorkspace& ws, const Eigen::Ref<const VecX>& q);

/// Forward kinematics, then the geometric Jacobian of the TCP into ws.J: column i maps q̇_i to the
/// TCP's linear velocity (m/s, rows 0–2) and angular velocity (rad/s, rows 3–5), both expressed in
/// `frame` (W: the chain base; T: the tool frame).
void jacobian(const KinematicChain& chain, ChainWorkspace& ws, const Eigen::Ref<const VecX>& q,
              JacobianFrame frame = JacobianFrame::kWorld);

/// The Jacobian at the configuration of the last `forward_kinematics` call on `ws` (saves the FK
/// when the caller has just computed it).
void jacobian_from_last_fk(const KinematicChain& chain, ChainWorkspace& ws,
                           JacobianFrame frame = JacobianFrame::kWorld);

/// The chain's reach (m): the largest distance of the TCP from the first joint's axis over
/// `samples` configurations drawn uniformly within the limits (continuous joints over ±π) from
/// `seed`; for an arm with a vertical base axis, its horizontal reach. 0 for a chain of no joints.
double sampled_reach(const KinematicChain& chain, int samples = 20000, std::uint64_t seed = 1);

/// Per-thread scratch space for forward kinematics of every link of a model.
struct TreeWorkspace {
  explicit TreeWorkspace(const RobotModel& model);
  std::vector<Pose> X_RL;       ///< pose of every link in the root link's frame R
  std::vector<double> joint_q;  ///< value of every joint (mimics resolved; 0 for fixed)
  /// Per joint, worked out once from the model: how the tree FK composes its pose.
  struct JointStep {
    bool plain_origin = false;  ///< the origin has no rotation
    /// For a revolute axis along ±x, ±y or ±z: the two columns it turns (i towards k) and the
    /// axis' sign; i < 0 for any other axis.
    std::int8_t i = -1, k = -1;
    double sign = 1.0;
  };
  std::vector<JointStep> steps;
  /// Per movable joint, in topological order: a step of `forward_kinematics_rigid`.
  struct RigidStep {
    int joint = -1;
    int parent_ref = -1;  ///< the rigid root of the joint's parent link
    /// The joint's origin in that rigid root's frame, the fixed joints between folded in.
    Pose X_FJ = Pose::Identity();
    bool plain_origin = false;  ///< X_FJ has no rotation
  };
  std::vector<RigidStep> rigid_steps;
};

/// Poses of all links for a model configuration q (size model.num_positions()), into ws.X_RL.
/// Precondition (checked, aborts): q.size() == model.num_positions().
void forward_kinematics(const RobotModel& model, TreeWorkspace& ws,
                        const Eigen::Ref<const VecX>& q);

/// Poses of the rigid roots only (`RobotModel::rigid_root`: the links that carry the others through
/// fixed joints) into ws.X_RL, with one composition per movable joint instead of one per joint. A
/// link below a fixed joint keeps whatever pose ws.X_RL held; its pose is its rigid root's times a
/// constant. Precondition (checked, aborts): q.size() == model.num_positions().
void forward_kinematics_rigid(const RobotModel& model, TreeWorkspace& ws,
                              const Eigen::Ref<const VecX>& q);

}  // namespace armkit
