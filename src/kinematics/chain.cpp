#include "armkit/kinematics/chain.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace armkit {

namespace {

// A rotation taking +z onto the unit vector `axis`, exact (signs only) for the axis-aligned cases
// so that merged transforms stay exact for the common URDFs.
Mat3 align_z_to(const Vec3& axis) {
  const Vec3 z = Vec3::UnitZ();
  for (int k = 0; k < 3; ++k) {
    for (double s : {1.0, -1.0}) {
      Vec3 e = Vec3::Zero();
      e[k] = s;
      if ((axis - e).norm() < 1e-15) {
        Mat3 R;
        if (k == 2) {
          R = s > 0 ? Mat3::Identity() : Mat3(Eigen::Vector3d(1, -1, -1).asDiagonal());
        } else if (k == 0) {  // z → ±x: columns (x', y', z') = (∓z... ) a right-handed permutation
          R << 0, 0, s, 0, 1, 0, -s, 0, 0;
        } else {  // z → ±y
          R << 1, 0, 0, 0, 0, s, 0, -s, 0;
        }
        return R;
      }
    }
  }
  return Eigen::Quaterniond::FromTwoVectors(z, axis).toRotationMatrix();
}

// Marks signed-permutation rotations (entries within 1e-15 of 0 or ±1, snapped to exact values) and
// zero translations, for which forward kinematics has cheaper exact paths.
void classify(KinematicChain::Element& e) {
  e.has_translation = e.p.cwiseAbs().maxCoeff() > 1e-15;
  if (!e.has_translation) e.p.setZero();
  int perm[3];
  double sign[3];
  for (int j = 0; j < 3; ++j) {
    perm[j] = -1;
    for (int i = 0; i < 3; ++i) {
      if (std::abs(std::abs(e.R(i, j)) - 1.0) < 1e-15) {
        perm[j] = i;
        sign[j] = e.R(i, j) > 0 ? 1.0 : -1.0;
      } else if (std::abs(e.R(i, j)) > 1e-15) {
        return;  // a general rotation
      }
    }
    if (perm[j] < 0) return;
  }
  Mat3 snapped = Mat3::Zero();
  for (int j = 0; j < 3; ++j) {
    snapped(perm[j], j) = sign[j];
    e.perm[j] = perm[j];
    e.perm_sign[j] = sign[j];
  }
  e.R = snapped;
}

struct Fixed {
  Mat3 R = Mat3::Identity();
  Vec3 p = Vec3::Zero();
  void then(const Mat3& R2, const Vec3& p2) {
    p += R * p2;
    R = R * R2;
  }
};

}  // namespace

std::shared_ptr<const KinematicChain> KinematicChain::extract(RobotModelPtr model,
                                                              const std::string& base,
                                                              const std::string& tip,
                                                              const Pose& X_tip_tcp) {
  if (!model) throw InvalidArgument("KinematicChain::extract: null model");
  const int b = model->link_index(base);
  const int t = model->link_index(tip);
  if (b == t)
    throw InvalidArgument("KinematicChain::extract: base and tip are the same link '" + base + "'");
  if (!X_tip_tcp.matrix().allFinite())
    throw InvalidArgument("KinematicChain::extract: TCP offset is not finite");

  auto ancestors = [&](int link) {
    std::vector<int> joints;  // joints from link up to the root
    while (model->link(link).parent_joint >= 0) {
      const int j = model->link(link).parent_joint;
      joints.push_back(j);
      link = model->joint(j).parent_link;
    }
    return joints;
  };
  std::vector<int> up = ancestors(b);
  std::vector<int> down = ancestors(t);
  // Drop the common part (from the common ancestor to the root).
  while (!up.empty() && !down.empty() && up.back() == down.back()) {
    up.pop_back();
    down.pop_back();
  }
  std::reverse(down.begin(), down.end());

  auto chain = std::shared_ptr<KinematicChain>(new KinematicChain());
  chain->model_ = model;
  chain->base_ = base;
  chain->tip_ = tip;
  chain->X_tip_tcp_ = X_tip_tcp;

  auto variable_of = [&](int joint) {
    for (size_t i = 0; i < chain->variables_.size(); ++i)
      if (chain->variables_[i] == joint) return static_cast<int>(i);
    chain->variables_.push_back(joint);
    return static_cast<int>(chain->variables_.size() - 1);
  };

  Fixed pending;
  auto add_motion = [&](const Joint& j, double direction) {
    const Mat3 Ra = align_z_to(j.axis);
    Element e;
    e.R = pending.R * Ra;
    e.p = pending.p;
    e.prismatic = j.type == JointType::kPrismatic;
    const int master = j.is_mimic() ? j.mimic.master : model->find_joint(j.name).value();
    e.variable = variable_of(master);
    e.scale = direction * (j.is_mimic() ? j.mimic.multiplier : 1.0);
    e.offset = direction * (j.is_mimic() ? j.mimic.offset : 0.0);
    classify(e);
    chain->elements_.push_back(e);
    pending = Fixed{Ra.transpose(), Vec3::Zero()};
  };
  for (int ji : up) {  // child → parent: motion(−q) then X_PJ⁻¹
    const Joint& j = model->joint(ji);
    if (j.is_movable()) add_motion(j, -1.0);
    const Pose inv = j.X_PJ.inverse();
    pending.then(inv.linear(), inv.translation());
  }
  for (int ji : down) {  // parent → child: X_PJ then motion(q)
    const Joint& j = model->joint(ji);
    pending.then(j.X_PJ.linear(), j.X_PJ.translation());
    if (j.is_movable()) add_motion(j, 1.0);
  }
  pending.then(X_tip_tcp.linear(), X_tip_tcp.translation());
  chain->R_end_ = pending.R;
  chain->p_end_ = pending.p;

  const int n = chain->dof();
  chain->lower_.resize(n);
  chain->upper_.resize(n);
  chain->velocity_.resize(n);
  chain->acceleration_.resize(n);
  chain->continuous_.assign(static_cast<size_t>(n), 0);
  chain->prismatic_.assign(static_cast<size_t>(n), 0);
  for (int i = 0; i < n; ++i) {
    const Joint& j = model->joint(chain->variables_[static_cast<size_t>(i)]);
    chain->positions_.push_back(j.position_index);
    chain->lower_[i] = j.limits.lower;
    chain->upper_[i] = j.limits.upper;
    chain->velocity_[i] = j.limits.velocity;
    chain->acceleration_[i] = j.limits.acceleration;
    chain->continuous_[static_cast<size_t>(i)] = j.type == JointType::kContinuous;
    chain->prismatic_[static_cast<size_t>(i)] = j.type == JointType::kPrismatic;
  }
  return chain;
}

std::vector<std::string> KinematicChain::variable_names() const {
  std::vector<std::string> names;
  for (int j : variables_) names.push_back(model_->joint(j).name);
  return names;
}

namespace {

void check_sizes(const KinematicChain& c, const char* fn, Eigen::Index chain_size,
                 Eigen::Index model_size) {
  if (chain_size != c.dof())
    throw InvalidArgument(std::string("KinematicChain::") + fn + ": the chain " + c.base_link() +
                          " -> " + c.tip_link() + " has " + std::to_string(c.dof()) +
                          " variables, q_chain has " + std::to_string(chain_size) + " values");
  if (model_size != c.model().num_positions())
    throw InvalidArgument(std::string("KinematicChain::") + fn + ": the model '" +
                          c.model().name() + "' has " + std::to_string(c.model().num_positions()) +
                          " positions, q_model has " + std::to_string(model_size) + " values");
}

}  // namespace

VecX KinematicChain::to_model(const Eigen::Ref<const VecX>& q_chain, VecX q_model) const {
  check_sizes(*this, "to_model", q_chain.size(), q_model.size());
  write_into_model(q_chain, q_model);
  return q_model;
}

VecX KinematicChain::from_model(const Eigen::Ref<const VecX>& q_model) const {
  check_sizes(*this, "from_model", dof(), q_model.size());
  VecX q_chain(dof());
  read_from_model(q_model, q_chain);
  return q_chain;
}

void KinematicChain::write_into_model(const Eigen::Ref<const VecX>& q_chain,
                                      Eigen::Ref<VecX> q_model) const {
  check_sizes(*this, "write_into_model", q_chain.size(), q_model.size());
  for (int i = 0; i < dof(); ++i) q_model[positions_[static_cast<size_t>(i)]] = q_chain[i];
}

void KinematicChain::read_from_model(const Eigen::Ref<const VecX>& q_model,
                                     Eigen::Ref<VecX> q_chain) const {
  check_sizes(*this, "read_from_model", q_chain.size(), q_model.size());
  for (int i = 0; i < dof(); ++i) q_chain[i] = q_model[positions_[static_cast<size_t>(i)]];
}

VecX KinematicChain::neutral() const {
  VecX q(dof());
  for (int i = 0; i < dof(); ++i) q[i] = is_continuous(i) ? 0.0 : 0.5 * (lower_[i] + upper_[i]);
  return q;
}

bool KinematicChain::within_limits(const Eigen::Ref<const VecX>& q, double tolerance) const {
  if (q.size() != dof()) return false;
  for (int i = 0; i < dof(); ++i) {
    if (!std::isfinite(q[i])) return false;
    if (is_continuous(i)) continue;
    if (q[i] < lower_[i] - tolerance || q[i] > upper_[i] + tolerance) return false;
  }
  return true;
}

std::shared_ptr<const KinematicChain> KinematicChain::extract_default(RobotModelPtr model) {
  if (!model) throw InvalidArgument("KinematicChain::extract_default: no model");
  const std::string base = model->link(model->root_link()).name;
  const std::string tip = default_tip_link(*model);
  return extract(std::move(model), base, tip);
}

std::string default_tip_link(const RobotModel& m) {
  for (const char* name : {"tool0", "tcp", "tool_frame"})
    if (m.find_link(name)) return name;
  int best = m.root_link(), best_n = -1;
  for (int l = 0; l < m.num_links(); ++l) {
    if (!m.link(l).child_joints.empty()) continue;
    int n = 0;
    for (int k = l; m.link(k).parent_joint >= 0; k = m.joint(m.link(k).parent_joint).parent_link)
      n += m.joint(m.link(k).parent_joint).is_movable() ? 1 : 0;
    if (n > best_n) best_n = n, best = l;
  }
  return m.link(best).name;
}

}  // namespace armkit
