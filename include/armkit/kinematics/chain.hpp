#pragma once
/// @file
/// A kinematic chain between two links of a model, compiled for fast forward kinematics: fixed
/// joints are merged and every joint frame is rotated so that it moves about (or along) its z axis.

#include <memory>
#include <string>
#include <vector>

#include "armkit/model/robot_model.hpp"

namespace armkit {

/// An immutable serial chain from `base` to `tip` with a tool frame (TCP) on the tip. The chain's
/// variables are the independent joints on the path (mimic joints follow their masters). The
/// chain's base link is its "world" frame W. Thread-safe to share.
class KinematicChain {
 public:
  /// One moving joint of the chain, after fixed transforms are merged.
  struct Element {
    Mat3 R = Mat3::Identity();  ///< rotation of the fixed transform before the motion
    Vec3 p = Vec3::Zero();      ///< translation of the fixed transform before the motion (m)
    bool prismatic = false;     ///< motion is a translation along z (else a rotation about z)
    int variable = 0;           ///< index into the chain's configuration vector
    double scale = 1.0;   ///< joint value = scale · q[variable] + offset (−1 when traversed
    double offset = 0.0;  ///< from child to parent, or the mimic multiplier)
    /// When R is a signed permutation (the usual axis-aligned URDF origin), column j of R is
    /// perm_sign[j] · e_{perm[j]} and FK skips the matrix product; perm[0] < 0 otherwise.
    int perm[3] = {-1, -1, -1};
    double perm_sign[3] = {1.0, 1.0, 1.0};
    bool has_translation = true;  ///< p is not exactly zero
  };

  /// Extracts the chain between any two links (the path may go up the tree and down again).
  /// `X_tip_tcp` places the tool frame on the tip link.
  /// @throws InvalidArgument if a link does not exist or base == tip.
  static std::shared_ptr<const KinematicChain> extract(RobotModelPtr model, const std::string& base,
                                                       const std::string& tip,
                                                       const Pose& X_tip_tcp = Pose::Identity());

  /// The chain from the root link to `default_tip_link(*model)`.
  static std::shared_ptr<const KinematicChain> extract_default(RobotModelPtr model);

  [[nodiscard]] int dof() const { return static_cast<int>(variables_.size()); }
  [[nodiscard]] const RobotModel& model() const { return *model_; }
  [[nodiscard]] const RobotModelPtr& model_ptr() const { return model_; }
  [[nodiscard]] const std::string& base_link() const { return base_; }
  [[nodiscard]] const std::string& tip_link() const { return tip_; }
  /// Model joint index of each chain variable.
  [[nodiscard]] const std::vector<int>& variable_joints() const { return variables_; }
  /// Names of the chain variables' joints.
  [[nodiscard]] std::vector<std::string> variable_names() const;
  /// Index of each chain variable in a model configuration (size model().num_positions()): the
  /// `Joint::position_index` of its joint.
  [[nodiscard]] const std::vector<int>& model_positions() const { return positions_; }

  /// A model configuration (size model().num_positions()) with the chain's variables set from
  /// `q_chain` (size dof(), rad or m) and every other position kept from `q_model`. IK answers
  /// in chain variables; collision checks and planners take model configurations.
  /// @throws InvalidArgument naming both sizes when a vector has the wrong size.
  [[nodiscard]] VecX to_model(const Eigen::Ref<const VecX>& q_chain, VecX q_model) const;
  /// The chain's variables (size dof()) read out of a model configuration.
  /// @throws InvalidArgument naming both sizes when q_model.size() != model().num_positions().
  [[nodiscard]] VecX from_model(const Eigen::Ref<const VecX>& q_model) const;
  /// `to_model` in place, allocating nothing: writes q_chain's entries into q_model.
  /// @throws InvalidArgument naming both sizes when a vector has the wrong size.
  void write_into_model(const Eigen::Ref<const VecX>& q_chain, Eigen::Ref<VecX> q_model) const;
  /// `from_model` into a caller's vector of size dof(), allocating nothing.
  /// @throws InvalidArgument naming both sizes when a vector has the wrong size.
  void read_from_model(const Eigen::Ref<const VecX>& q_model, Eigen::Ref<VecX> q_chain) const;
  /// Limits per variable (rad or m; ±inf for continuous joints), velocity (rad/s or m/s),
  /// acceleration (rad/s² or m/s²).
  [[nodiscard]] const VecX& lower() const { return lower_; }
  [[nodiscard]] const VecX& upper() const { return upper_; }
  [[nodiscard]] const VecX& max_velocity() const { return velocity_; }
  [[nodiscard]] const VecX& max_acceleration() const { return acceleration_; }
  /// True when variable i is a continuous (unlimited revolute) joint.
  [[nodiscard]] bool is_continuous(int i) const { return continuous_[static_cast<size_t>(i)] != 0; }
  /// True when variable i is prismatic.
  [[nodiscard]] bool is_prismatic(int i) const { return prismatic_[static_cast<size_t>(i)] != 0; }
  /// The middle of the limits (0 for continuous joints).
  [[nodiscard]] VecX neutral() const;
  /// True when q has dof() finite entries within the limits (plus `tolerance`, rad or m).
  [[nodiscard]] bool within_limits(const Eigen::Ref<const VecX>& q, double tolerance = 0.0) const;

  [[nodiscard]] const std::vector<Element>& elements() const { return elements_; }
  /// Fixed transform from the last element's frame to the TCP.
  [[nodiscard]] const Mat3& R_end() const { return R_end_; }
  [[nodiscard]] const Vec3& p_end() const { return p_end_; }
  /// The tool frame on the tip link.
  [[nodiscard]] const Pose& X_tip_tcp() const { return X_tip_tcp_; }

 private:
  KinematicChain() = default;
  RobotModelPtr model_;
  std::string base_, tip_;
  std::vector<int> variables_;
  std::vector<int> positions_;  // model position index of each variable
  std::vector<Element> elements_;
  Mat3 R_end_ = Mat3::Identity();
  Vec3 p_end_ = Vec3::Zero();
  Pose X_tip_tcp_ = Pose::Identity();
  VecX lower_, upper_, velocity_, acceleration_;
  std::vector<char> continuous_, prismatic_;
};

using KinematicChainPtr = std::shared_ptr<const KinematicChain>;

/// The tool link an arm's chain ends at when none is named: a link called `tool0`, `tcp` or
/// `tool_frame`, else the leaf link with the most movable joints above it (the first such).
std::string default_tip_link(const RobotModel& model);

}  // namespace armkit
