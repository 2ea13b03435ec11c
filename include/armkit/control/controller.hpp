#pragma once
/// @file
/// Joint controllers for servo arms: the three rows of the seed paper's Table 1.
///  - open loop: the servo is commanded the reference angle (its own loop does the rest);
///  - PID: command = reference + PID(reference − potentiometer angle), per joint, with the
///    derivative on the filtered measurement, anti-windup and a correction limit;
///  - hybrid: PID plus model feedforward. The model torque τ = I·θ̈ + b·θ̇ + τ_g (I from the link
///    inertials and the servo rotor, b the joint's viscous and gear friction, τ_g from the
///    inertials and the payload) is turned into the angle error the servo's own loop needs to
///    produce it at the reference speed (`ServoUnit::error_for`).
/// The controller only sees the nominal servo data, never the simulated unit's.

#include <memory>
#include <string>
#include <vector>

#include "armkit/control/pid.hpp"
#include "armkit/control/servo_model.hpp"
#include "armkit/kinematics/chain.hpp"
#include "armkit/kinematics/forward_kinematics.hpp"
#include "armkit/kinematics/statics.hpp"

namespace armkit {

/// Which controller.
enum class ControllerKind { kOpenLoop, kPid, kHybrid };
const char* to_string(ControllerKind kind);
/// "open-loop", "pid" or "hybrid". @throws InvalidArgument naming the accepted values.
ControllerKind controller_kind_from_string(const std::string& name);

/// Controller settings. Gains act on angles: the output is a correction of the commanded servo
/// angle (rad) per rad of tracking error.
struct ControllerSettings {
  ControllerKind kind = ControllerKind::kHybrid;
  double rate_hz = 1000.0;  ///< control rate (Hz)
  double kp = 0.3;          ///< rad of command per rad of error
  double ki = 6.0;          ///< 1/s
  /// s. Kd·de/dt = Kd·θ̇_ref − Kd·θ̇_meas: the reference half is fed forward (PID: on every joint;
  /// hybrid, whose model feedforward carries the servo's lag: where the measurement half acts),
  /// the measurement half goes through the filtered derivative (see derivative_min_armature).
  double kd = 0.02;
  double derivative_filter_s = 0.02;  ///< s
  /// The measurement's derivative acts only on joints whose servo's reflected rotor inertia is at
  /// least this (kg·m²): the heavy shoulder and elbow servos. On light wrist servos the derivative
  /// of the quantised pot reading (0.2° steps every few ms) costs more tracking than its damping
  /// gives.
  double derivative_min_armature = 0.01;
  double setpoint_weight = 1.0;         ///< b of the proportional term
  double max_correction_rad = 0.26;     ///< |PID output| limit (rad), 15°
  double antiwindup_gain = 20.0;        ///< back-calculation (1/s)
  double integral_limit_rad = 0.07;     ///< |integral term| limit (rad), 4°: covers gravity droop
  double integration_zone_rad = 0.035;  ///< integrate only while |error| ≤ this (rad), 2°
  /// Hybrid: command this far ahead along the reference (s). A hobby servo takes a new pulse once
  /// per frame and holds it for the frame, so on average it acts half a frame late.
  double preview_s = 0.010;
  /// PID and hybrid: low-pass time constant on the pot reading (s); its lag is compensated along
  /// the reference velocity.
  double measurement_filter_s = 0.005;
  /// PID and hybrid: errors within ±fraction·(backlash + servo dead band)/2 of a joint are left
  /// alone (the servo cannot resolve them; correcting them makes the loop hunt).
  double error_deadband_fraction = 1.0;
  ServoAssumptions servo;  ///< the servo model the feedforward uses (nominal)
};

/// A controller for the joints of one chain. Not thread-safe; `update` allocates nothing.
class JointController {
 public:
  /// `chain`: base → tip of the commanded joints (its variables are the joints, in order);
  /// `servos`: the servo data file. @throws InvalidArgument when a joint has no servo, or the
  /// settings are invalid (the message names the setting).
  JointController(std::shared_ptr<const KinematicChain> chain, const ServoTable& servos,
                  ControllerSettings settings);

  /// Resets the PID states to the measured angles `q` (rad).
  void reset(const Eigen::Ref<const VecX>& q);
  /// The payload held: `mass` (kg) at `p_tip_com` (m, tip link frame). Mass 0: none.
  void set_payload(double mass, const Vec3& p_tip_com);

  /// One control period: reference angle, velocity and acceleration (rad, rad/s, rad/s²) and the
  /// measured angle (rad) → the servo angles to command (rad).
  const VecX& update(const Eigen::Ref<const VecX>& q_ref, const Eigen::Ref<const VecX>& qd_ref,
                     const Eigen::Ref<const VecX>& qdd_ref, const Eigen::Ref<const VecX>& q_meas);
  /// The same for a reading taken before the period (telemetry): the error is taken against
  /// `q_ref_at_reading`, the reference of the moment it was taken, so that a late reading is
  /// not mistaken for a lagging arm (which the PID would drive ahead of the reference).
  const VecX& update(const Eigen::Ref<const VecX>& q_ref, const Eigen::Ref<const VecX>& qd_ref,
                     const Eigen::Ref<const VecX>& qdd_ref, const Eigen::Ref<const VecX>& q_meas,
                     const Eigen::Ref<const VecX>& q_ref_at_reading);

  /// Model torque τ = I·θ̈ + b·θ̇ + τ_g of the last update (N·m per joint); computed for every
  /// controller kind (the safety monitor's thermal model uses it).
  [[nodiscard]] const VecX& model_torque() const { return torque_; }
  /// The hybrid controller's model feedforward at a reference (rad of servo command per joint):
  /// the angle error each servo needs to produce the model torque at the reference speed,
  /// `ServoUnit::error_for(τ, q̇)`. `update` adds it (with the preview along the velocity) for
  /// the hybrid controller; a device that runs the hybrid loop itself gets it over its link.
  /// Updates `model_torque()`; allocates nothing.
  const VecX& model_feedforward(const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& qd,
                                const Eigen::Ref<const VecX>& qdd);
  /// The model torque at a reference without updating any state (N·m).
  VecX compute_model_torque(const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& qd,
                            const Eigen::Ref<const VecX>& qdd);
  [[nodiscard]] const ControllerSettings& settings() const { return settings_; }
  [[nodiscard]] const std::vector<ServoUnit>& servos() const { return units_; }
  [[nodiscard]] int dof() const { return static_cast<int>(units_.size()); }

 private:
  void model_torque_into(const Eigen::Ref<const VecX>& q, const Eigen::Ref<const VecX>& qd,
                         const Eigen::Ref<const VecX>& qdd, VecX& out);
  std::shared_ptr<const KinematicChain> chain_;
  ControllerSettings settings_;
  std::vector<ServoUnit> units_;
  std::vector<Pid<double>> pid_;
  std::vector<std::vector<int>> outboard_links_;  // links moved by each joint
  std::vector<double> error_deadband_;            // rad, per joint
  std::vector<double> damping_;     // joint viscous damping from the model (N·m·s/rad)
  std::vector<PointMass> payload_;  // 0 or 1 entries
  TreeWorkspace ws_;
  Vec3 gravity_ = kStandardGravity;  // m/s², root frame
  VecX q_full_, torque_, command_, filtered_, feedforward_;
};

}  // namespace armkit
