#include "armkit/kinematics/forward_kinematics.hpp"

#include <cmath>
#include <numbers>

#include "armkit/core/check.hpp"
#include "armkit/core/random.hpp"
#include "armkit/core/sincos.hpp"

namespace armkit {

ChainWorkspace::ChainWorkspace(const KinematicChain& chain)
    : R_WE(chain.elements().size(), Mat3::Identity()),
      p_WE(chain.elements().size(), Vec3::Zero()),
      J(6, chain.dof()),
      cs_(chain.elements().size(), {0.0, 0.0}) {}

void forward_kinematics(const KinematicChain& chain, ChainWorkspace& ws,
                        const Eigen::Ref<const VecX>& q) {
  ARMKIT_CHECK(q.size() == chain.dof(), "forward_kinematics: q has the wrong size");
  const auto& elements = chain.elements();
  const size_t n = elements.size();
  // The trigonometry first: independent calls that pipeline, out of the dependent matrix chain.
  for (size_t k = 0; k < n; ++k) {
    const auto& e = elements[k];
    const double v = e.scale * q[e.variable] + e.offset;
    if (e.prismatic) {
      ws.cs_[k][0] = v;
    } else {
      sin_cos(v, ws.cs_[k][1], ws.cs_[k][0]);
    }
  }
  // Column-major 3×3 rotation R and translation p of the current frame in W.
  double R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  double p[3] = {0, 0, 0};
  double F[9];
  for (size_t k = 0; k < n; ++k) {
    const auto& e = elements[k];
    if (e.has_translation) {
      const double x = e.p.x(), y = e.p.y(), z = e.p.z();
      p[0] += R[0] * x + R[3] * y + R[6] * z;
      p[1] += R[1] * x + R[4] * y + R[7] * z;
      p[2] += R[2] * x + R[5] * y + R[8] * z;
    }
    if (e.perm[0] >= 0) {
      for (int j = 0; j < 3; ++j) {
        const double* c = R + 3 * e.perm[j];
        const double sg = e.perm_sign[j];
        F[3 * j] = sg * c[0];
        F[3 * j + 1] = sg * c[1];
        F[3 * j + 2] = sg * c[2];
      }
    } else {
      const double* M = e.R.data();
      for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 3; ++i)
          F[3 * j + i] = R[i] * M[3 * j] + R[3 + i] * M[3 * j + 1] + R[6 + i] * M[3 * j + 2];
    }
    if (e.prismatic) {
      const double v = ws.cs_[k][0];
      for (int i = 0; i < 9; ++i) R[i] = F[i];
      p[0] += v * F[6];
      p[1] += v * F[7];
      p[2] += v * F[8];
    } else {
      // R = F · Rz(v): only the x and y columns change.
      const double c = ws.cs_[k][0], s = ws.cs_[k][1];
      for (int i = 0; i < 3; ++i) {
        R[i] = c * F[i] + s * F[3 + i];
        R[3 + i] = c * F[3 + i] - s * F[i];
        R[6 + i] = F[6 + i];
      }
    }
    ws.R_WE[k] = Eigen::Map<const Mat3>(R);
    ws.p_WE[k] = Eigen::Map<const Vec3>(p);
  }
  const Eigen::Map<const Mat3> Rm(R);
  ws.X_WT.translation() = Eigen::Map<const Vec3>(p) + Rm * chain.p_end();
  ws.X_WT.linear() = Rm * chain.R_end();
}

Pose tcp_pose(const KinematicChain& chain, ChainWorkspace& ws, const Eigen::Ref<const VecX>& q) {
  forward_kinematics(chain, ws, q);
  return ws.X_WT;
}

void jacobian(const KinematicChain& chain, ChainWorkspace& ws, const Eigen::Ref<const VecX>& q,
              JacobianFrame frame) {
  forward_kinematics(chain, ws, q);
  jacobian_from_last_fk(chain, ws, frame);
}

void jacobian_from_last_fk(const KinematicChain& chain, ChainWorkspace& ws, JacobianFrame frame) {
  ws.J.setZero();
  const Vec3 p_WT = ws.X_WT.translation();
  const auto& elements = chain.elements();
  for (size_t k = 0; k < elements.size(); ++k) {
    const auto& e = elements[k];
    const Vec3 z = ws.R_WE[k].col(2);
    auto col = ws.J.col(e.variable);
    if (e.prismatic) {
      col.head<3>() += e.scale * z;
    } else {
      col.head<3>() += e.scale * z.cross(p_WT - ws.p_WE[k]);
      col.tail<3>() += e.scale * z;
    }
  }
  if (frame == JacobianFrame::kTool) {
    const Mat3 R_TW = ws.X_WT.linear().transpose();
    for (int i = 0; i < ws.J.cols(); ++i) {
      ws.J.col(i).head<3>() = R_TW * ws.J.col(i).head<3>();
      ws.J.col(i).tail<3>() = R_TW * ws.J.col(i).tail<3>();
    }
  }
}

TreeWorkspace::TreeWorkspace(const RobotModel& model)
    : X_RL(static_cast<size_t>(model.num_links()), Pose::Identity()),
      joint_q(static_cast<size_t>(model.num_joints()), 0.0),
      steps(static_cast<size_t>(model.num_joints())) {
  for (int n = 0; n < model.num_joints(); ++n) {
    const Joint& j = model.joint(n);
    auto& st = steps[static_cast<size_t>(n)];
    st.plain_origin = j.X_PJ.linear().isIdentity(0.0);
    const double ax = j.axis.x(), ay = j.axis.y(), az = j.axis.z();
    if (ax == 0.0 && ay == 0.0 && std::abs(az) == 1.0) {
      st.i = 0, st.k = 1, st.sign = az;
    } else if (ay == 0.0 && az == 0.0 && std::abs(ax) == 1.0) {
      st.i = 1, st.k = 2, st.sign = ax;
    } else if (az == 0.0 && ax == 0.0 && std::abs(ay) == 1.0) {
      st.i = 2, st.k = 0, st.sign = ay;
    }
  }
  // The rigid steps: each movable joint's origin in its parent's rigid root, through the fixed
  // joints between them.
  for (int ji : model.topological_joints()) {
    const Joint& j = model.joint(ji);
    if (!j.is_movable()) continue;
    RigidStep rs;
    rs.joint = ji;
    Pose X = j.X_PJ;
    int link = j.parent_link;
    while (model.link(link).parent_joint >= 0) {
      const Joint& up = model.joint(model.link(link).parent_joint);
      if (up.is_movable()) break;
      X = up.X_PJ * X;
      link = up.parent_link;
    }
    rs.parent_ref = link;
    rs.X_FJ = X;
    rs.plain_origin = X.linear().isIdentity(0.0);
    rigid_steps.push_back(rs);
  }
}

namespace {

/// X.linear() ← X.linear() · R(axis, angle). An axis along x, y or z (most URDF joints) turns two
/// columns in place, with 12 products instead of a 3×3 matrix product and Rodrigues' formula.
void rotate_about(Pose& X, const TreeWorkspace::JointStep& st, const Vec3& axis, double angle) {
  auto L = X.linear();
  if (st.i < 0) {
    L = L * Eigen::AngleAxisd(angle, axis).toRotationMatrix();
    return;
  }
  double s = 0.0, c = 1.0;
  sin_cos(st.sign * angle, s, c);
  const Vec3 ci = L.col(st.i), ck = L.col(st.k);
  L.col(st.i) = c * ci + s * ck;
  L.col(st.k) = c * ck - s * ci;
}

/// A joint's value in configuration q: its entry, its master's through the mimic, or 0 (fixed).
double joint_value(const std::vector<Joint>& joints, const Joint& j,
                   const Eigen::Ref<const VecX>& q) {
  if (j.position_index >= 0) return q[j.position_index];
  if (j.is_mimic())
    return j.mimic.multiplier * q[joints[static_cast<size_t>(j.mimic.master)].position_index] +
           j.mimic.offset;
  return 0.0;
}

/// X_RC ← X_RP · X_PJ · motion(j, v), the product of the isometries by parts (Eigen would
/// multiply the 4×4 matrices). `plain`: X_PJ has no rotation.
void compose_joint(const Pose& X_RP, const Pose& X_PJ, bool plain, const Joint& j,
                   const TreeWorkspace::JointStep& st, double v, Pose& X_RC) {
  if (plain)
    X_RC.linear() = X_RP.linear();
  else
    X_RC.linear().noalias() = X_RP.linear() * X_PJ.linear();
  X_RC.translation().noalias() = X_RP.linear() * X_PJ.translation();
  X_RC.translation() += X_RP.translation();
  switch (j.type) {
    case JointType::kRevolute:
    case JointType::kContinuous:
      if (v != 0.0) rotate_about(X_RC, st, j.axis, v);
      break;
    case JointType::kPrismatic:
      X_RC.translation() += X_RC.linear() * (v * j.axis);
      break;
    case JointType::kFixed:
      break;
  }
}

}  // namespace

void forward_kinematics(const RobotModel& model, TreeWorkspace& ws,
                        const Eigen::Ref<const VecX>& q) {
  ARMKIT_CHECK(q.size() == model.num_positions(), "forward_kinematics: q has the wrong size");
  const auto& joints = model.joints();
  for (size_t i = 0; i < joints.size(); ++i) ws.joint_q[i] = joint_value(joints, joints[i], q);
  ws.X_RL[static_cast<size_t>(model.root_link())].setIdentity();
  for (int ji : model.topological_joints()) {
    const Joint& j = joints[static_cast<size_t>(ji)];
    const auto& st = ws.steps[static_cast<size_t>(ji)];
    compose_joint(ws.X_RL[static_cast<size_t>(j.parent_link)], j.X_PJ, st.plain_origin, j, st,
                  ws.joint_q[static_cast<size_t>(ji)], ws.X_RL[static_cast<size_t>(j.child_link)]);
  }
}

void forward_kinematics_rigid(const RobotModel& model, TreeWorkspace& ws,
                              const Eigen::Ref<const VecX>& q) {
  ARMKIT_CHECK(q.size() == model.num_positions(), "forward_kinematics_rigid: q has the wrong size");
  const auto& joints = model.joints();
  ws.X_RL[static_cast<size_t>(model.root_link())].setIdentity();
  for (const auto& rs : ws.rigid_steps) {
    const Joint& j = joints[static_cast<size_t>(rs.joint)];
    compose_joint(ws.X_RL[static_cast<size_t>(rs.parent_ref)], rs.X_FJ, rs.plain_origin, j,
                  ws.steps[static_cast<size_t>(rs.joint)], joint_value(joints, j, q),
                  ws.X_RL[static_cast<size_t>(j.child_link)]);
  }
}

double sampled_reach(const KinematicChain& chain, int samples, std::uint64_t seed) {
  if (chain.elements().empty()) return 0.0;
  ChainWorkspace ws(chain);
  VecX q = chain.neutral();
  SplitMix64 rng{seed};
  double reach = 0.0;
  for (int k = 0; k < samples; ++k) {
    for (int i = 0; i < chain.dof(); ++i) {
      const double u = rng.uniform();
      const double lo = chain.is_continuous(i) ? -std::numbers::pi : chain.lower()[i];
      const double hi = chain.is_continuous(i) ? std::numbers::pi : chain.upper()[i];
      q[i] = lo + u * (hi - lo);
    }
    forward_kinematics(chain, ws, q);
    const Vec3 d = ws.X_WT.translation() - ws.p_WE[0];
    const Vec3 axis = ws.R_WE[0].col(2);
    reach = std::max(reach, (d - d.dot(axis) * axis).norm());
  }
  return reach;
}

}  // namespace armkit
