#include "armkit/control/controller.hpp"

#include <cmath>

#include "armkit/core/enum_names.hpp"
#include "armkit/core/error.hpp"

namespace armkit {
namespace {
const RobotModel& model_of(const std::shared_ptr<const KinematicChain>& chain) {
  if (!chain) throw InvalidArgument("JointController: null chain");
  return chain->model();
}

// The gain of Kd·θ̇_ref fed forward on a joint driven by `unit` (s).
double reference_rate_gain(const ControllerSettings& settings, const ServoUnit& unit) {
  // PID: on every joint, for the servo's own loop trails a moving command by a lag that grows
  // with the speed. Hybrid: its model feedforward already carries that lag (ServoUnit::error_for),
  // so the reference half only goes where the measurement half would brake the motion.
  const bool measured = unit.armature >= settings.derivative_min_armature;
  return settings.kind == ControllerKind::kPid || measured ? settings.kd : 0.0;
}

}  // namespace

constexpr EnumName<ControllerKind> kControllerKindNames[] = {
    {ControllerKind::kOpenLoop, "open-loop"},
    {ControllerKind::kPid, "pid"},
    {ControllerKind::kHybrid, "hybrid"}};

const char* to_string(ControllerKind kind) {
  return enum_name(kControllerKindNames, kind, "?");
}

ControllerKind controller_kind_from_string(const std::string& name) {
  if (name == "open_loop" || name == "openloop") return ControllerKind::kOpenLoop;
  if (const auto kind = enum_from_name(kControllerKindNames, name)) return *kind;
  throw InvalidArgument("controller '" + name + "': expected " +
                        enum_names_text(kControllerKindNames));
}

JointController::JointController(std::shared_ptr<const KinematicChain> chain,
                                 const ServoTable& servos, ControllerSettings settings)
    : chain_(std::move(chain)), settings_(settings), ws_(model_of(chain_)) {
  const RobotModel& model = chain_->model();
  units_ = make_servo_units(servos, chain_->variable_names(), settings_.servo);
  if (!(settings_.rate_hz > 0) || !std::isfinite(settings_.rate_hz))
    throw InvalidArgument("controller: rate_hz must be > 0");
  PidConfig pc;
  pc.kp = settings_.kp;
  pc.ki = settings_.ki;
  pc.kd = settings_.kd;
  pc.derivative_filter_s = settings_.derivative_filter_s;
  pc.setpoint_weight = settings_.setpoint_weight;
  pc.out_min = -settings_.max_correction_rad;
  pc.out_max = settings_.max_correction_rad;
  pc.dt_s = 1.0 / settings_.rate_hz;
  pc.antiwindup_gain = settings_.antiwindup_gain;
  pc.integral_limit = settings_.integral_limit_rad;
  pc.integration_zone = settings_.integration_zone_rad;
  if (!(settings_.preview_s >= 0) || !std::isfinite(settings_.preview_s) ||
      !(settings_.measurement_filter_s >= 0) || !std::isfinite(settings_.measurement_filter_s) ||
      !(settings_.error_deadband_fraction >= 0) ||
      !std::isfinite(settings_.error_deadband_fraction))
    throw InvalidArgument(
        "controller: preview_s, measurement_filter_s and error_deadband_fraction must be ≥ 0");
  if (const char* why = validate(pc)) throw InvalidArgument(std::string("controller: ") + why);
  for (int i = 0; i < dof(); ++i) {
    PidConfig pj = pc;
    const auto& u = units_[static_cast<size_t>(i)];
    if (u.armature < settings_.derivative_min_armature) pj.kd = 0;
    error_deadband_.push_back(settings_.error_deadband_fraction * 0.5 * (u.backlash + u.deadband));
    pid_.emplace_back(pj);
  }
  // Which links each joint moves: the subtree below its child link.
  for (int ji : chain_->variable_joints()) {
    const Joint& j = model.joint(ji);
    damping_.push_back(j.damping);
    std::vector<int> links, stack{j.child_link};
    while (!stack.empty()) {
      const int l = stack.back();
      stack.pop_back();
      links.push_back(l);
      for (int cj : model.link(l).child_joints) stack.push_back(model.joint(cj).child_link);
    }
    outboard_links_.push_back(links);
  }
  q_full_ = model.neutral_configuration();
  filtered_ = VecX::Zero(dof());
  torque_ = VecX::Zero(dof());
  command_ = VecX::Zero(dof());
  feedforward_ = VecX::Zero(dof());
  payload_.reserve(1);
}

void JointController::reset(const Eigen::Ref<const VecX>& q) {
  if (q.size() != dof()) throw InvalidArgument("JointController::reset: wrong size");
  for (int i = 0; i < dof(); ++i) pid_[static_cast<size_t>(i)].reset(q[i]);
  filtered_ = q;
}

void JointController::set_payload(double mass, const Vec3& p_tip_com) {
  if (!(mass >= 0) || !std::isfinite(mass) || !p_tip_com.allFinite())
    throw InvalidArgument("JointController::set_payload: mass must be finite and ≥ 0");
  payload_.clear();
  if (mass > 0)
    payload_.push_back(PointMass{chain_->model().link_index(chain_->tip_link()), mass, p_tip_com});
}

void JointController::model_torque_into(const Eigen::Ref<const VecX>& q,
                                        const Eigen::Ref<const VecX>& qd,
                                        const Eigen::Ref<const VecX>& qdd, VecX& out) {
  const RobotModel& model = chain_->model();
  chain_->write_into_model(q, q_full_);
  forward_kinematics(model, ws_, q_full_);
  const auto& vars = chain_->variable_joints();
  for (int i = 0; i < dof(); ++i) {
    const Joint& j = model.joint(vars[static_cast<size_t>(i)]);
    // The joint frame in the root frame: the child link's frame at q (URDF: child = joint frame).
    const Pose& X_RC = ws_.X_RL[static_cast<size_t>(j.child_link)];
    const Vec3 a = X_RC.linear() * j.axis;
    const Vec3 p = X_RC.translation();
    double inertia = units_[static_cast<size_t>(i)].armature;
    Vec3 moment = Vec3::Zero();  // Σ m·r (kg·m) of everything the joint moves
    for (int l : outboard_links_[static_cast<size_t>(i)]) {
      const auto& in = model.link(l).inertial;
      if (!in) continue;
      const Pose& X = ws_.X_RL[static_cast<size_t>(l)];
      const Vec3 r = X * in->com - p;
      const Vec3 ar = a.cross(r);
      const Vec3 a_L = X.linear().transpose() * a;
      inertia += in->mass * ar.squaredNorm() + a_L.dot(in->inertia * a_L);
      moment += in->mass * r;
    }
    for (const auto& pm : payload_) {
      const Vec3 r = ws_.X_RL[static_cast<size_t>(pm.link)] * pm.p_L - p;
      inertia += pm.mass * a.cross(r).squaredNorm();
      moment += pm.mass * r;
    }
    // Holding torque against gravity: −a·(Σ m·r × g).
    const double tau_g = -a.dot(moment.cross(gravity_));
    const auto& u = units_[static_cast<size_t>(i)];
    const double w = qd[i];
    const double coulomb = w > 1e-3 ? u.friction : (w < -1e-3 ? -u.friction : 0.0);
    out[i] = inertia * qdd[i] + damping_[static_cast<size_t>(i)] * w + coulomb + tau_g;
  }
}

VecX JointController::compute_model_torque(const Eigen::Ref<const VecX>& q,
                                           const Eigen::Ref<const VecX>& qd,
                                           const Eigen::Ref<const VecX>& qdd) {
  VecX out(dof());
  model_torque_into(q, qd, qdd, out);
  return out;
}

const VecX& JointController::model_feedforward(const Eigen::Ref<const VecX>& q,
                                               const Eigen::Ref<const VecX>& qd,
                                               const Eigen::Ref<const VecX>& qdd) {
  model_torque_into(q, qd, qdd, torque_);
  for (int i = 0; i < dof(); ++i)
    feedforward_[i] = units_[static_cast<size_t>(i)].error_for(torque_[i], qd[i]);
  return feedforward_;
}

const VecX& JointController::update(const Eigen::Ref<const VecX>& q_ref,
                                    const Eigen::Ref<const VecX>& qd_ref,
                                    const Eigen::Ref<const VecX>& qdd_ref,
                                    const Eigen::Ref<const VecX>& q_meas) {
  return update(q_ref, qd_ref, qdd_ref, q_meas, q_ref);
}

const VecX& JointController::update(const Eigen::Ref<const VecX>& q_ref,
                                    const Eigen::Ref<const VecX>& qd_ref,
                                    const Eigen::Ref<const VecX>& qdd_ref,
                                    const Eigen::Ref<const VecX>& q_meas,
                                    const Eigen::Ref<const VecX>& q_ref_at_reading) {
  model_feedforward(q_ref, qd_ref, qdd_ref);
  for (int i = 0; i < dof(); ++i) {
    const auto k = static_cast<size_t>(i);
    double cmd = q_ref[i];
    if (settings_.kind != ControllerKind::kOpenLoop) {
      const double ff = settings_.kind == ControllerKind::kHybrid
                            ? feedforward_[i] + settings_.preview_s * qd_ref[i]
                            : 0.0;
      // The PID corrects around the reference (and the feedforward); its output is the
      // correction, limited, with the feedforward outside the integrator.
      // Kd·de/dt = Kd·θ̇_ref − Kd·θ̇_meas: the reference's half, known exactly from the plan,
      // enters as feedforward (reference_rate_gain); the measurement's half runs through the
      // PID's filtered derivative (no kick on a setpoint step), on the heavy servos only.
      // The pot reading is low-pass filtered (its lag compensated along the reference), and
      // errors the servo cannot resolve, within its backlash and dead band, are not corrected:
      // chasing them makes the loop hunt.
      const double a = 1.0 / (1.0 + settings_.measurement_filter_s * settings_.rate_hz);
      filtered_[i] += a * (q_meas[i] - filtered_[i]);
      const double dz = error_deadband_[k];
      double e = q_ref_at_reading[i] - (filtered_[i] + settings_.measurement_filter_s * qd_ref[i]);
      e = e > dz ? e - dz : (e < -dz ? e + dz : 0.0);
      cmd += ff + pid_[k].step(q_ref[i], q_ref[i] - e,
                               reference_rate_gain(settings_, units_[k]) * qd_ref[i]);
    }
    command_[i] = cmd;
  }
  return command_;
}

}  // namespace armkit
