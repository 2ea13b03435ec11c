#pragma once
// Private: what the pick-and-place pipeline, its validation and the scenario check share.

#include <chrono>
#include <cmath>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "armkit/collision/collision_model.hpp"
#include "armkit/collision/collision_scene.hpp"
#include "armkit/kinematics/forward_kinematics.hpp"
#include "armkit/model/load.hpp"
#include "armkit/plan/plan.hpp"
#include "armkit/planning/planner.hpp"
#include "armkit/task/scenario.hpp"

namespace armkit {
namespace task_detail {

using Clock = std::chrono::steady_clock;
inline double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

constexpr const char* kFingerLeft = "gripper/finger_left";
constexpr const char* kFingerRight = "gripper/finger_right";
constexpr const char* kPalm = "gripper/palm";

inline Pose translate(const Vec3& t) {
  Pose X = Pose::Identity();
  X.translation() = t;
  return X;
}

/// The robot, its collision world with the scene and objects, the gripper on the tip.
struct Setup {
  RobotModelPtr model;
  KinematicChainPtr chain;
  std::shared_ptr<CollisionScene> world;
  std::shared_ptr<MeshCache> meshes;  // the meshes the world has read, for another setup to share
  PlanningGroup group;
  std::string base, tip;
  std::vector<std::string> tip_body;  // links rigidly joined to the tip (the gripper touches them)
  GripperSpec gripper;
  Pose X_tip_tcp = Pose::Identity();
  std::vector<std::string> gripper_parts;

  /// Finger boxes at a gap, palm behind them, attached to the tip.
  void set_gap(double gap) {
    for (const auto& id : gripper_parts) world->remove_object(id);
    gripper_parts.clear();
    const double L = gripper.finger.z();
    auto part = [&](const char* id, const Vec3& size, const Vec3& centre_in_tcp) {
      SceneObjectDescription o;
      o.id = id;
      Geometry g;
      g.type = GeometryType::kBox;
      g.size = size;
      o.shapes.push_back(g);
      world->attach_object(o, tip, X_tip_tcp * translate(centre_in_tcp), tip_body);
      gripper_parts.push_back(id);
    };
    const Vec3 fsize(gripper.finger.y(), gripper.finger.x(), L);  // depth x, across y, length z
    const double y = 0.5 * gap + 0.5 * gripper.finger.x();
    part(kFingerLeft, fsize, Vec3(0, y, -0.5 * L));
    part(kFingerRight, fsize, Vec3(0, -y, -0.5 * L));
    if ((gripper.palm.array() > 0).all())
      part(kPalm, gripper.palm, Vec3(0, 0, -L - 0.5 * gripper.palm.z()));
    // The gripper's own parts touch each other by design.
    for (size_t i = 0; i < gripper_parts.size(); ++i)
      for (size_t k = i + 1; k < gripper_parts.size(); ++k)
        world->set_allowed(gripper_parts[i], gripper_parts[k], true);
  }

  Pose link_pose(const VecX& full, const std::string& link) const {
    TreeWorkspace ws(*model);
    forward_kinematics(*model, ws, full);
    return ws.X_RL[static_cast<size_t>(model->link_index(link))];
  }
};

inline SceneObjectDescription as_object(const ScenarioShape& s) {
  SceneObjectDescription o;
  o.id = s.id;
  o.X_WO = s.geometry.X_LG;
  Geometry g = s.geometry;
  g.X_LG = Pose::Identity();
  o.shapes.push_back(g);
  o.where = s.where;
  return o;
}

/// The setup of a scenario. Setups of one scenario that share `meshes` read each mesh once (null:
/// a cache of its own).
inline Setup make_setup(const Scenario& s, std::shared_ptr<MeshCache> meshes = nullptr) {
  Setup st;
  st.meshes = meshes ? std::move(meshes) : std::make_shared<MeshCache>();
  st.model = load_robot(s.robot_file);
  const RobotModel& m = *st.model;
  st.base = m.link(m.root_link()).name;
  if (!s.tip.empty()) {
    if (!m.find_link(s.tip))
      throw ParseError(s.robot_where,
                       "robot.tip: '" + s.tip + "' is not a link of '" + m.name() + "'");
    st.tip = s.tip;
  } else if (m.find_link("tool0")) {
    st.tip = "tool0";
  } else {
    // The last link of the longest chain from the root.
    int best = m.root_link(), depth_best = 0;
    for (int l = 0; l < m.num_links(); ++l) {
      int d = 0;
      for (int k = l; m.link(k).parent_joint >= 0; k = m.joint(m.link(k).parent_joint).parent_link)
        ++d;
      if (d > depth_best) {
        depth_best = d;
        best = l;
      }
    }
    st.tip = m.link(best).name;
  }
  st.X_tip_tcp = s.X_tip_tcp;
  st.chain = KinematicChain::extract(st.model, st.base, st.tip, s.X_tip_tcp);
  st.group = PlanningGroup::from_chain(m, st.base, st.tip);
  // Links rigidly joined to the tip: up through fixed joints, then everything fixed below.
  std::vector<int> stack{m.rigid_root(m.link_index(st.tip))};
  while (!stack.empty()) {
    const int l = stack.back();
    stack.pop_back();
    st.tip_body.push_back(m.link(l).name);
    for (int j : m.link(l).child_joints)
      if (m.joint(j).type == JointType::kFixed) stack.push_back(m.joint(j).child_link);
  }
  for (const auto& l : s.gripper.touch_links) {
    if (!m.find_link(l))
      throw ParseError(s.robot_where,
                       "tool.gripper.touch_links: '" + l + "' is not a link of '" + m.name() + "'");
    st.tip_body.push_back(l);
  }
  AllowedCollisionMatrix acm = [&] {
    if (s.srdf_file.empty()) return compute_acm(st.model);
    const Srdf srdf = load_srdf(s.srdf_file);
    (void)validate_srdf(m, srdf);  // its errors; a robot name that differs is no error here
    return AllowedCollisionMatrix::from_srdf(m, srdf);
  }();
  st.world = std::make_shared<CollisionScene>(
      std::make_shared<const CollisionModel>(st.model, acm, CollisionOptions{}, st.meshes));
  // A shape's own problems (a mesh that cannot be read) carry the scenario line of the shape.
  auto add = [&](const ScenarioShape& sh, const char* what) {
    try {
      st.world->add_object(as_object(sh));
    } catch (const ParseError&) {
      throw;
    } catch (const Error& e) {
      throw ParseError(sh.where, std::string(what) + " '" + sh.id + "': " + e.what());
    }
  };
  for (const auto& sh : s.scene) add(sh, "scene");
  for (const auto& o : s.objects) add(o, "object");
  st.gripper = s.gripper;
  st.set_gap(s.gripper.open_width);
  return st;
}

/// `validate_plan` on a setup whose meshes come from `meshes` (null: read afresh).
std::string validate_plan_with(const Scenario& s, const Plan& plan,
                               std::shared_ptr<MeshCache> meshes);

/// A grasp: the TCP pose and the object's width between the fingers.
struct Grasp {
  Pose X_WT;
  double width = 0.0;
};

inline double yaw_of(const Mat3& R) {
  return std::atan2(R(1, 0), R(0, 0));
}

/// Width of a shape along a world direction, and its half height along world z.
inline double extent_along(const Geometry& g, const Mat3& R_WO, const Vec3& dir) {
  switch (g.type) {
    case GeometryType::kBox: {
      const Vec3 d = R_WO.transpose() * dir;
      return (d.cwiseAbs().array() * g.size.array()).sum();
    }
    case GeometryType::kCylinder: {
      const Vec3 d = R_WO.transpose() * dir;
      return 2.0 * g.size.x() * std::sqrt(std::max(0.0, 1.0 - d.z() * d.z())) +
             std::abs(d.z()) * g.size.y();
    }
    case GeometryType::kSphere:
      return 2.0 * g.size.x();
    case GeometryType::kMesh:
      return 0.0;
  }
  return 0.0;
}

inline std::vector<Grasp> grasp_candidates(const Geometry& g, const Pose& X_BO_in,
                                           GraspStrategy strategy, const GripperSpec& gripper,
                                           const Pose& X_WB = Pose::Identity()) {
  // Worked out in the world (top-down is the world's down), returned in the base frame.
  const Pose X_WO = X_WB * X_BO_in;
  const Pose X_BW = X_WB.inverse();
  std::vector<Grasp> out;
  const Mat3 R = X_WO.linear();
  const double half_height = 0.5 * extent_along(g, R, Vec3::UnitZ());
  const int n = g.type == GeometryType::kBox ? 4 : 8;
  const double yaw0 = g.type == GeometryType::kBox ? yaw_of(R) : 0.0;
  if (strategy == GraspStrategy::kTopDown) {
    // Fingertips at the centre, or higher so that the palm stays above a tall object.
    const double L = gripper.finger.z();
    const double z = X_WO.translation().z() + std::max(0.0, half_height - (L - 0.005));
    for (int k = 0; k < n; ++k) {
      const double yaw = yaw0 + 2.0 * std::numbers::pi * k / n;
      Pose X = Pose::Identity();
      X.linear() = (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) *
                    Eigen::AngleAxisd(std::numbers::pi, Vec3::UnitX()))
                       .toRotationMatrix();
      X.translation() = Vec3(X_WO.translation().x(), X_WO.translation().y(), z);
      out.push_back({X_BW * X, extent_along(g, R, X.linear().col(1))});
    }
  } else {
    // Side: the tool points horizontally from the robot's axis towards the object.
    const Vec3 base_in_world = X_WB.translation();
    Vec3 d(X_WO.translation().x() - base_in_world.x(), X_WO.translation().y() - base_in_world.y(),
           0.0);
    if (d.norm() < 1e-6) d = Vec3::UnitX();
    d.normalize();
    for (double dy : {0.0, 0.3, -0.3, 0.6, -0.6}) {
      const Vec3 z = Eigen::AngleAxisd(dy, Vec3::UnitZ()) * d;
      for (double roll : {0.0, std::numbers::pi}) {
        const Vec3 y = Eigen::AngleAxisd(roll, z) * Vec3::UnitZ().cross(z).normalized();
        Pose X = Pose::Identity();
        X.linear().col(0) = y.cross(z);
        X.linear().col(1) = y;
        X.linear().col(2) = z;
        X.translation() = X_WO.translation();
        out.push_back({X_BW * X, extent_along(g, R, y)});
      }
    }
  }
  return out;
}

}  // namespace task_detail

namespace task_detail {
/// Reads a scenario (scenario.cpp): stops at the first error, or collects them all.
Scenario read_scenario(const std::filesystem::path& file, std::vector<std::string>* errors);
}  // namespace task_detail

}  // namespace armkit
