// Grasp candidates from an object's geometry: approaches normal to a box's faces, along or around
// a cylinder's axis, around a sphere; the fingers close across the faces they touch.

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "task_detail.hpp"

namespace armkit::task_detail {

namespace {

/// A face or a side counts as level (the world-down approach is square to it) within this.
constexpr double kLevel = 1e-9;
/// A side approach is at most 45° off horizontal.
constexpr double kSideMaxUp = 0.71;

/// The TCP frame with its z along `approach` (into the object) and y along `closing`.
Pose tcp_frame(const Vec3& approach, const Vec3& closing, const Vec3& at) {
  Pose X = Pose::Identity();
  const Vec3 z = approach.normalized();
  const Vec3 y = (closing - closing.dot(z) * z).normalized();
  X.linear().col(0) = y.cross(z);
  X.linear().col(1) = y;
  X.linear().col(2) = z;
  X.translation() = at;
  return X;
}

/// The TCP at the object's centre, moved back along `n` (out of the face it enters) so that the
/// palm stays clear of an object deeper than the fingers are long.
Vec3 grasp_point(const Vec3& centre, const Vec3& n, double half_depth, const GripperSpec& gripper) {
  return centre + n * std::max(0.0, half_depth - (gripper.finger.z() - 0.005));
}

/// Level top-down grasps (tool pointing along the world's down): `n` yaws from `yaw0`.
void level_top_down(const Geometry& g, const Pose& X_WO, double yaw0, int n,
                    const GripperSpec& gripper, std::vector<Grasp>& out) {
  const Mat3 R = X_WO.linear();
  const double half_height = 0.5 * extent_along(g, R, Vec3::UnitZ());
  const double L = gripper.finger.z();
  const double z = X_WO.translation().z() + std::max(0.0, half_height - (L - 0.005));
  for (int k = 0; k < n; ++k) {
    const double yaw = yaw0 + 2.0 * std::numbers::pi * k / n;
    Pose X = Pose::Identity();
    X.linear() =
        (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(std::numbers::pi, Vec3::UnitX()))
            .toRotationMatrix();
    X.translation() = Vec3(X_WO.translation().x(), X_WO.translation().y(), z);
    out.push_back({X, extent_along(g, R, X.linear().col(1))});
  }
}

/// A box's grasps through the face with outward normal `s·a_i`: the fingers close across each of
/// the other two axes that `closing_ok` accepts, in both senses.
template <class ClosingOk>
void box_face(const Geometry& g, const Pose& X_WO, int i, double s, const GripperSpec& gripper,
              ClosingOk&& closing_ok, std::vector<Grasp>& out) {
  const Mat3 R = X_WO.linear();
  const Vec3 n = s * R.col(i);
  const Vec3 at = grasp_point(X_WO.translation(), n, 0.5 * g.size[i], gripper);
  // The order of the level top-down yaws: -b, +c, +b, -c.
  const int b = (i + 2) % 3, c = (i + 1) % 3;
  const std::array<std::pair<int, double>, 4> closings{{{b, -1.0}, {c, 1.0}, {b, 1.0}, {c, -1.0}}};
  for (const auto& [axis, sense] : closings) {
    const Vec3 y = sense * R.col(axis);
    if (!closing_ok(y)) continue;
    out.push_back({tcp_frame(-n, y, at), g.size[axis]});
  }
}

void box_grasps(const Geometry& g, const Pose& X_WO, GraspStrategy strategy,
                const GripperSpec& gripper, const Vec3& radial, std::vector<Grasp>& out) {
  const Mat3 R = X_WO.linear();
  const Vec3 up = Vec3::UnitZ();
  struct Face {
    int axis;
    double sense, up_dot;
  };
  std::vector<Face> faces;
  for (int i = 0; i < 3; ++i)
    for (double s : {1.0, -1.0}) faces.push_back({i, s, s * R.col(i).dot(up)});
  if (strategy == GraspStrategy::kTopDown) {
    const Face top =
        *std::max_element(faces.begin(), faces.end(),
                          [](const Face& a, const Face& b) { return a.up_dot < b.up_dot; });
    if (top.up_dot > 1.0 - kLevel && top.axis == 2) {
      level_top_down(g, X_WO, yaw_of(R), 4, gripper, out);
      return;
    }
    box_face(
        g, X_WO, top.axis, top.sense, gripper, [](const Vec3&) { return true; }, out);
    return;
  }
  // Side: the faces within 45° of vertical that face the robot or stand across from it, the one
  // that faces it most squarely first; the fingers close across a horizontal-ish axis.
  std::vector<Face> side;
  for (const Face& f : faces)
    if (std::abs(f.up_dot) < kSideMaxUp && -(f.sense * R.col(f.axis)).dot(radial) > -1e-6)
      side.push_back(f);
  std::stable_sort(side.begin(), side.end(), [&](const Face& a, const Face& b) {
    return (a.sense * R.col(a.axis)).dot(radial) < (b.sense * R.col(b.axis)).dot(radial);
  });
  for (const Face& f : side)
    box_face(
        g, X_WO, f.axis, f.sense, gripper,
        [&](const Vec3& y) { return std::abs(y.dot(up)) < kSideMaxUp; }, out);
}

/// Grasps around an axis `a` through `centre`: approaches perpendicular to it at `headings`
/// (angles about `a` from `z0`), closing across the diameter (both senses), then along `a` when
/// `along` is true.
void around_axis(const Geometry& g, const Pose& X_WO, const Vec3& a, const Vec3& z0,
                 const std::vector<double>& headings, bool along, const GripperSpec& gripper,
                 std::vector<Grasp>& out) {
  const Mat3 R = X_WO.linear();
  for (double h : headings) {
    const Vec3 z = Eigen::AngleAxisd(h, a) * z0;
    const Vec3 across = a.cross(z).normalized();
    const Vec3 at = grasp_point(X_WO.translation(), -z, 0.5 * extent_along(g, R, z), gripper);
    for (double sense : {1.0, -1.0})
      out.push_back({tcp_frame(z, sense * across, at), extent_along(g, R, across)});
    if (along)
      for (double sense : {1.0, -1.0})
        out.push_back({tcp_frame(z, sense * a, at), extent_along(g, R, a)});
  }
}

void round_grasps(const Geometry& g, const Pose& X_WO, GraspStrategy strategy,
                  const GripperSpec& gripper, const Vec3& radial, std::vector<Grasp>& out) {
  const Mat3 R = X_WO.linear();
  const Vec3 up = Vec3::UnitZ();
  const bool cylinder = g.type == GeometryType::kCylinder;
  const Vec3 axis = cylinder ? Vec3(R.col(2)) : up;
  const double axis_up = std::abs(axis.dot(up));
  if (strategy == GraspStrategy::kTopDown) {
    if (axis_up > 1.0 - kLevel) {
      level_top_down(g, X_WO, 0.0, 8, gripper, out);
      return;
    }
    if (axis_up > std::cos(std::numbers::pi / 4)) {
      // Down the axis through the end that faces up; across the diameter at eight rolls.
      const Vec3 n = axis.dot(up) > 0 ? axis : Vec3(-axis);
      Vec3 ref = n.cross(Vec3::UnitX());
      if (ref.norm() < 1e-6) ref = n.cross(Vec3::UnitY());
      const Vec3 at = grasp_point(X_WO.translation(), n, 0.5 * g.size.y(), gripper);
      for (int k = 0; k < 8; ++k) {
        const Vec3 y = Eigen::AngleAxisd(2.0 * std::numbers::pi * k / 8, n) * ref.normalized();
        out.push_back({tcp_frame(-n, y, at), 2.0 * g.size.x()});
      }
      return;
    }
    // A lying cylinder from above: the approach closest to the world's down, square to the axis.
    const Vec3 z0 = (-up - (-up).dot(axis) * axis).normalized();
    around_axis(g, X_WO, axis, z0, {0.0}, true, gripper, out);
    return;
  }
  // Side: horizontal-ish approaches around the axis, the one from the robot first.
  if (axis_up > std::cos(std::numbers::pi / 4)) {
    // An upright cylinder or a sphere: headings about the vertical from the radial direction.
    Vec3 z0 = radial - radial.dot(axis) * axis;
    if (z0.norm() < 1e-6) z0 = axis.unitOrthogonal();
    around_axis(g, X_WO, axis, z0.normalized(), {0.0, 0.3, -0.3, 0.6, -0.6}, false, gripper, out);
    return;
  }
  // A lying cylinder: approaches square to its axis, the most horizontal first.
  Vec3 z0 = radial - radial.dot(axis) * axis;
  if (z0.norm() < 1e-6) z0 = (-up - (-up).dot(axis) * axis);
  around_axis(g, X_WO, axis, z0.normalized(), {0.0, 0.3, -0.3}, true, gripper, out);
}

}  // namespace

double extent_along(const Geometry& g, const Mat3& R_WO, const Vec3& dir) {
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

double thickness_across(const Geometry& g, const Mat3& R_WO, const Vec3& dir) {
  const Vec3 d = (R_WO.transpose() * dir).cwiseAbs();
  switch (g.type) {
    case GeometryType::kBox: {
      Eigen::Index i = 0;
      d.maxCoeff(&i);
      return g.size[i];
    }
    case GeometryType::kCylinder:
      return d.z() > std::sqrt(0.5) ? g.size.y() : 2.0 * g.size.x();
    case GeometryType::kSphere:
      return 2.0 * g.size.x();
    case GeometryType::kMesh:
      return 0.0;
  }
  return 0.0;
}

std::vector<Pose> place_orientations(const Scenario& s, const PickPlaceTask& task,
                                     const Pose& X_WO_pick, const Grasp& g) {
  std::vector<Pose> out;
  auto at_place = [&](const Mat3& R) {
    Pose X = Pose::Identity();
    X.linear() = R;
    X.translation() = task.place.xyz;
    out.push_back(X);
  };
  if (!task.place_grasp) {
    at_place(task.place.rpy
                 ? rotation_from_rpy(task.place.rpy->x(), task.place.rpy->y(), task.place.rpy->z())
                 : X_WO_pick.linear());
    return out;
  }
  // The object in the tool's frame stays as grasped; the tool points as the strategy says.
  const Mat3 R_TO = g.X_WT.linear().transpose() * X_WO_pick.linear();
  const Vec3 up = s.up;
  if (*task.place_grasp == GraspStrategy::kTopDown) {
    // Tool down; the fingers' closing direction as at the pick (levelled), then turned by 90°.
    Vec3 y0 = g.X_WT.linear().col(1);
    y0 -= y0.dot(up) * up;
    if (y0.norm() < 1e-6) y0 = up.unitOrthogonal();
    y0.normalize();
    for (int k = 0; k < 4; ++k) {
      const Vec3 y = Eigen::AngleAxisd(k * std::numbers::pi / 2, up) * y0;
      at_place(tcp_frame(-up, y, Vec3::Zero()).linear() * R_TO);
    }
    return out;
  }
  // Side: the tool horizontal, pointing away from the robot at the place.
  Vec3 radial = task.place.xyz - task.place.xyz.dot(up) * up;
  if (radial.norm() < 1e-6) radial = up.unitOrthogonal();
  radial.normalize();
  for (double h : {0.0, 0.3, -0.3, 0.6, -0.6}) {
    const Vec3 z = Eigen::AngleAxisd(h, up) * radial;
    for (double sense : {1.0, -1.0})
      at_place(tcp_frame(z, sense * up.cross(z), Vec3::Zero()).linear() * R_TO);
  }
  return out;
}

std::vector<Grasp> grasp_candidates(const Geometry& g, const Pose& X_BO, GraspStrategy strategy,
                                    const GripperSpec& gripper, const Pose& X_WB) {
  // Worked out in the world (top-down is the world's down), returned in the base frame.
  const Pose X_WO = X_WB * X_BO;
  Vec3 radial(X_WO.translation().x() - X_WB.translation().x(),
              X_WO.translation().y() - X_WB.translation().y(), 0.0);
  if (radial.norm() < 1e-6) radial = Vec3::UnitX();
  radial.normalize();
  std::vector<Grasp> out;
  if (g.type == GeometryType::kBox)
    box_grasps(g, X_WO, strategy, gripper, radial, out);
  else if (g.type == GeometryType::kCylinder || g.type == GeometryType::kSphere)
    round_grasps(g, X_WO, strategy, gripper, radial, out);
  const Pose X_BW = X_WB.inverse();
  for (Grasp& c : out) {
    c.across = thickness_across(g, X_WO.linear(), c.X_WT.linear().col(1));
    c.X_WT = X_BW * c.X_WT;
  }
  return out;
}

}  // namespace armkit::task_detail
