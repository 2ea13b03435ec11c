#include "armkit/model/robot_model.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <sstream>
#include <unordered_map>

#include "load_util.hpp"
#include "number.hpp"

namespace armkit {

namespace {

using detail::num_text;

std::string vec_text(const Vec3& v) {
  return "(" + num_text(v.x()) + ", " + num_text(v.y()) + ", " + num_text(v.z()) + ")";
}

bool is_length(double v) {
  return std::isfinite(v) && v > 0.0 && v <= detail::kMaxLength;
}

Geometry posed(const char* fn, GeometryType type, const Pose& X_LG) {
  if (!X_LG.matrix().allFinite())
    throw InvalidArgument(std::string("Geometry::") + fn + ": X_LG is not finite (NaN or inf)");
  Geometry g;
  g.type = type;
  g.X_LG = X_LG;
  return g;
}

}  // namespace

Geometry Geometry::box(const Vec3& size, const Pose& X_LG) {
  if (!is_length(size.x()) || !is_length(size.y()) || !is_length(size.z()))
    throw InvalidArgument(
        "Geometry::box: edge lengths must be positive, finite and at most 1000 m, found " +
        vec_text(size));
  Geometry g = posed("box", GeometryType::kBox, X_LG);
  g.size = size;
  return g;
}

Geometry Geometry::cylinder(double radius, double length, const Pose& X_LG) {
  if (!is_length(radius) || !is_length(length))
    throw InvalidArgument(
        "Geometry::cylinder: radius and length must be positive, finite and at most 1000 m, "
        "found radius " +
        num_text(radius) + ", length " + num_text(length));
  Geometry g = posed("cylinder", GeometryType::kCylinder, X_LG);
  g.size = Vec3(radius, length, 0.0);
  return g;
}

Geometry Geometry::sphere(double radius, const Pose& X_LG) {
  if (!is_length(radius))
    throw InvalidArgument(
        "Geometry::sphere: radius must be positive, finite and at most 1000 m, found " +
        num_text(radius));
  Geometry g = posed("sphere", GeometryType::kSphere, X_LG);
  g.size = Vec3(radius, 0.0, 0.0);
  return g;
}

Geometry Geometry::mesh(const std::filesystem::path& file, const Vec3& scale, const Pose& X_LG) {
  if (file.empty()) throw InvalidArgument("Geometry::mesh: empty file name");
  if (!scale.allFinite() || (scale.array() <= 0.0).any() ||
      (scale.array() > detail::kMaxLength).any())
    throw InvalidArgument("Geometry::mesh: scale must be in (0, 1000] on every axis, found " +
                          vec_text(scale));
  Geometry g = posed("mesh", GeometryType::kMesh, X_LG);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec))
    throw FileError("Geometry::mesh: " + file.string() + ": no such mesh file");
  g.mesh_uri = file.string();
  g.mesh_path = std::filesystem::absolute(file).lexically_normal().string();
  g.mesh_scale = scale;
  return g;
}

const char* to_string(JointType type) {
  return enum_name(detail::kJointTypeNames, type, "?");
}

int RobotModel::rigid_root(int link) const {
  int ref = link;
  while (links_.at(static_cast<size_t>(ref)).parent_joint >= 0) {
    const Joint& j = joints_[static_cast<size_t>(links_[static_cast<size_t>(ref)].parent_joint)];
    if (j.type != JointType::kFixed) break;
    ref = j.parent_link;
  }
  return ref;
}

std::optional<int> RobotModel::find_link(const std::string& name) const {
  for (size_t i = 0; i < links_.size(); ++i)
    if (links_[i].name == name) return static_cast<int>(i);
  return std::nullopt;
}

std::optional<int> RobotModel::find_joint(const std::string& name) const {
  for (size_t i = 0; i < joints_.size(); ++i)
    if (joints_[i].name == name) return static_cast<int>(i);
  return std::nullopt;
}

int RobotModel::link_index(const std::string& name) const {
  if (auto i = find_link(name)) return *i;
  std::string known;
  for (const auto& l : links_) known += (known.empty() ? "" : ", ") + l.name;
  throw InvalidArgument("robot '" + name_ + "': no link named '" + name + "' (links: " + known +
                        ")");
}

int RobotModel::joint_index(const std::string& name) const {
  if (auto i = find_joint(name)) return *i;
  throw InvalidArgument("robot '" + name_ + "': no joint named '" + name + "'");
}

VecX RobotModel::lower_limits() const {
  VecX v(num_positions());
  for (int i = 0; i < num_positions(); ++i) v[i] = joints_[position_joints_[i]].limits.lower;
  return v;
}

VecX RobotModel::upper_limits() const {
  VecX v(num_positions());
  for (int i = 0; i < num_positions(); ++i) v[i] = joints_[position_joints_[i]].limits.upper;
  return v;
}

VecX RobotModel::neutral_configuration() const {
  VecX v(num_positions());
  for (int i = 0; i < num_positions(); ++i) {
    const auto& l = joints_[position_joints_[i]].limits;
    v[i] = (std::isfinite(l.lower) && std::isfinite(l.upper)) ? 0.5 * (l.lower + l.upper) : 0.0;
  }
  return v;
}

double RobotModel::total_mass() const {
  double m = 0.0;
  for (const auto& l : links_)
    if (l.inertial) m += l.inertial->mass;
  return m;
}

RobotModelBuilder::RobotModelBuilder(std::string name, std::string source_file)
    : name_(std::move(name)), source_file_(std::move(source_file)) {}

void RobotModelBuilder::add_link(Link link, SourceLocation where) {
  if (where.file.empty()) where.file = source_file_;
  links_.push_back(std::move(link));
  link_where_.push_back(std::move(where));
}

void RobotModelBuilder::add_joint(Joint joint, const std::string& parent, const std::string& child,
                                  const std::string& mimic_master, SourceLocation where) {
  if (where.file.empty()) where.file = source_file_;
  joints_.push_back({std::move(joint), parent, child, mimic_master, std::move(where)});
}

void RobotModelBuilder::set_acceleration_note(std::string note) {
  acceleration_note_ = std::move(note);
}

void RobotModelBuilder::add_warning(std::string warning) {
  loader_warnings_.push_back(std::move(warning));
}

namespace {

bool finite_pose(const Pose& X) {
  return X.matrix().allFinite();
}

void check_geometry(const Geometry& g, const std::string& what, const SourceLocation& where) {
  if (!finite_pose(g.X_LG)) throw ParseError(where, what + ": origin is not finite (NaN or inf)");
  if (!g.size.allFinite() || !g.mesh_scale.allFinite())
    throw ParseError(where, what + ": size or scale is not finite (NaN or inf)");
  switch (g.type) {
    case GeometryType::kBox:
      if ((g.size.array() <= 0.0).any())
        throw ParseError(where, what + ": box size must be three positive lengths");
      break;
    case GeometryType::kCylinder:
      if (g.size.x() <= 0.0 || g.size.y() <= 0.0)
        throw ParseError(where, what + ": cylinder needs a positive radius and length");
      break;
    case GeometryType::kSphere:
      if (g.size.x() <= 0.0) throw ParseError(where, what + ": sphere needs a positive radius");
      break;
    case GeometryType::kMesh:
      if (g.mesh_uri.empty()) throw ParseError(where, what + ": mesh without a filename");
      if ((g.mesh_scale.array() <= 0.0).any() || (g.mesh_scale.array() > detail::kMaxLength).any())
        throw ParseError(where, what + ": mesh scale " + vec_text(g.mesh_scale) +
                                    " must be in (0, 1000] on every axis");
      break;
  }
}

void check_inertial(const Inertial& in, const std::string& link, const SourceLocation& where,
                    std::vector<std::string>& warnings) {
  const std::string what = "link '" + link + "': inertial";
  if (!std::isfinite(in.mass) || !in.com.allFinite() || !in.inertia.allFinite())
    throw ParseError(where, what + " is not finite (NaN or inf)");
  if (in.mass < 0.0)
    throw ParseError(where, what + ": mass must be >= 0 kg, found " + num_text(in.mass));
  if (in.mass == 0.0) return;
  const Mat3 sym = 0.5 * (in.inertia + in.inertia.transpose());
  if ((in.inertia - sym).norm() > 1e-9 * (1.0 + in.inertia.norm()))
    throw ParseError(where, what + ": inertia matrix is not symmetric");
  Eigen::SelfAdjointEigenSolver<Mat3> es(sym, Eigen::EigenvaluesOnly);
  const Vec3 ev = es.eigenvalues();
  auto moments = [&] {
    return "(principal moments " + num_text(ev[0]) + ", " + num_text(ev[1]) + ", " +
           num_text(ev[2]) + " kg*m^2)";
  };
  if (ev.cwiseAbs().maxCoeff() == 0.0) {
    // A point mass: common in public URDFs for frames that carry mass but no shape.
    warnings.push_back(where.str() + ": " + what +
                       ": mass without rotational inertia (point mass)");
    return;
  }
  if (ev.minCoeff() <= 0.0)
    throw ParseError(where, what + ": inertia is not positive definite " + moments());
  // Principal moments of a rigid body obey the triangle inequality; public URDFs often break it a
  // little (rounded CAD export), which simulators tolerate, so it is a warning.
  const double tol = 1e-6 * ev.sum();
  if (ev[0] + ev[1] < ev[2] - tol)
    warnings.push_back(where.str() + ": " + what +
                       ": principal moments violate the triangle inequality " + moments());
}

/// A joint's origin, axis (normalised here), limits and dynamics: finite and consistent. A
/// continuous joint's position limits become infinite; negative velocity and effort limits (some
/// public URDFs write -1 for "unknown") become 0 with a warning.
void check_joint_values(Joint& j, const std::string& what, const SourceLocation& where,
                        std::vector<std::string>& warnings) {
  if (!finite_pose(j.X_PJ)) throw ParseError(where, what + ": origin is not finite (NaN or inf)");
  if (j.is_movable()) {
    if (!j.axis.allFinite()) throw ParseError(where, what + ": axis is not finite (NaN or inf)");
    const double n = j.axis.norm();
    if (n < 1e-9) throw ParseError(where, what + ": axis is zero; expected a non-zero vector");
    j.axis /= n;
  }
  auto& lim = j.limits;
  if (std::isnan(lim.lower) || std::isnan(lim.upper) || !std::isfinite(lim.velocity) ||
      !std::isfinite(lim.effort) || !std::isfinite(lim.acceleration) || !std::isfinite(j.damping) ||
      !std::isfinite(j.friction) || !std::isfinite(j.mimic.multiplier) ||
      !std::isfinite(j.mimic.offset))
    throw ParseError(where, what + ": limits or dynamics are not finite (NaN or inf)");
  if (j.type == JointType::kContinuous) {
    lim.lower = -std::numeric_limits<double>::infinity();
    lim.upper = std::numeric_limits<double>::infinity();
  } else if (j.is_movable()) {
    if (!std::isfinite(lim.lower) || !std::isfinite(lim.upper))
      throw ParseError(where, what + ": position limits are not finite (NaN or inf)");
    if (lim.lower > lim.upper)
      throw ParseError(where, what + ": lower limit " + num_text(lim.lower) +
                                  " is greater than upper limit " + num_text(lim.upper));
  }
  if (lim.acceleration < 0.0)
    throw ParseError(where, what + ": the acceleration limit must be >= 0");
  if (lim.velocity < 0.0) {
    warnings.push_back(where.str() + ": " + what + ": negative velocity limit taken as not given");
    lim.velocity = 0.0;
  }
  if (lim.effort < 0.0) {
    warnings.push_back(where.str() + ": " + what + ": negative effort limit taken as not given");
    lim.effort = 0.0;
  }
}

/// Mimic masters: must exist, be movable and not themselves mimic. `Joints` is the builder's list
/// of pending joints.
template <class Joints>
void resolve_mimics(Joints& joints, const std::unordered_map<std::string, int>& joint_by_name,
                    std::vector<std::string>& warnings) {
  for (auto& pj : joints) {
    if (pj.mimic_master.empty()) {
      pj.joint.mimic.master = -1;
      continue;
    }
    const std::string what = "joint '" + pj.joint.name + "': mimic";
    auto m = joint_by_name.find(pj.mimic_master);
    if (m == joint_by_name.end())
      throw ParseError(pj.where,
                       what + " names joint '" + pj.mimic_master + "', which does not exist");
    const auto& master = joints[static_cast<size_t>(m->second)];
    if (!pj.joint.is_movable()) {
      warnings.push_back(pj.where.str() + ": " + what + " on a fixed joint is ignored");
      pj.joint.mimic.master = -1;
      continue;
    }
    if (!master.joint.is_movable() || !master.mimic_master.empty() || &master == &pj)
      throw ParseError(pj.where, what + " master '" + pj.mimic_master +
                                     "' must be a movable joint that is not itself a mimic");
    pj.joint.mimic.master = m->second;
  }
}

/// Exactly one root (returned in `root`); every link reachable from it (else there is a cycle).
/// Returns the joints breadth-first from the root.
template <class Joints>
std::vector<int> joints_from_root(const std::vector<Link>& links,
                                  const std::vector<SourceLocation>& link_where,
                                  const Joints& joints, int& root) {
  std::vector<int> roots;
  for (size_t i = 0; i < links.size(); ++i)
    if (links[i].parent_joint < 0) roots.push_back(static_cast<int>(i));
  if (roots.empty()) {
    const auto& pj = joints.front();
    throw ParseError(pj.where,
                     "the joints form a cycle: every link has a parent, so there is no root");
  }
  if (roots.size() > 1) {
    std::string names;
    for (int r : roots)
      names += (names.empty() ? "'" : ", '") + links[static_cast<size_t>(r)].name + "'";
    throw ParseError(
        link_where[static_cast<size_t>(roots[1])],
        "several root links (" + names + "); expected one tree, connect them with joints");
  }
  root = roots.front();
  // Breadth-first from the root: parents precede children, file order is kept among siblings, and a
  // link never reached sits on a cycle.
  std::vector<int> topo;
  std::vector<char> seen(links.size(), 0);
  std::vector<int> queue{root};
  seen[static_cast<size_t>(root)] = 1;
  for (size_t qi = 0; qi < queue.size(); ++qi) {
    for (int ji : links[static_cast<size_t>(queue[qi])].child_joints) {
      topo.push_back(ji);
      const int child = joints[static_cast<size_t>(ji)].joint.child_link;
      seen[static_cast<size_t>(child)] = 1;
      queue.push_back(child);
    }
  }
  for (size_t i = 0; i < links.size(); ++i) {
    if (!seen[i]) {
      throw ParseError(link_where[i],
                       "link '" + links[i].name +
                           "' is part of a cycle of joints (not reachable from root '" +
                           links[static_cast<size_t>(root)].name + "')");
    }
  }
  return topo;
}

}  // namespace

RobotModelPtr RobotModelBuilder::build() {
  auto model = std::shared_ptr<RobotModel>(new RobotModel());
  model->name_ = name_;
  model->provenance_.source_file = source_file_;
  model->provenance_.acceleration_note = acceleration_note_;
  warnings_ = loader_warnings_;

  if (links_.empty()) throw ParseError({source_file_}, "robot '" + name_ + "' has no links");

  std::unordered_map<std::string, int> link_by_name;
  for (size_t i = 0; i < links_.size(); ++i) {
    Link& l = links_[i];
    const auto& where = link_where_[i];
    if (l.name.empty()) throw ParseError(where, "link without a name");
    if (!link_by_name.emplace(l.name, static_cast<int>(i)).second)
      throw ParseError(where, "duplicate link name '" + l.name + "'");
    if (l.inertial) check_inertial(*l.inertial, l.name, where, warnings_);
    for (const auto& g : l.visuals) check_geometry(g, "link '" + l.name + "': visual", where);
    for (const auto& g : l.collisions) check_geometry(g, "link '" + l.name + "': collision", where);
    l.parent_joint = -1;
    l.child_joints.clear();
  }

  std::unordered_map<std::string, int> joint_by_name;
  for (size_t i = 0; i < joints_.size(); ++i) {
    auto& pj = joints_[i];
    Joint& j = pj.joint;
    const auto& where = pj.where;
    if (j.name.empty()) throw ParseError(where, "joint without a name");
    if (!joint_by_name.emplace(j.name, static_cast<int>(i)).second)
      throw ParseError(where, "duplicate joint name '" + j.name + "'");
    const std::string what = "joint '" + j.name + "'";
    auto p = link_by_name.find(pj.parent);
    if (p == link_by_name.end())
      throw ParseError(where, what + ": parent link '" + pj.parent + "' does not exist");
    auto c = link_by_name.find(pj.child);
    if (c == link_by_name.end())
      throw ParseError(where, what + ": child link '" + pj.child + "' does not exist");
    if (p->second == c->second)
      throw ParseError(where, what + ": parent and child are the same link '" + pj.parent + "'");
    j.parent_link = p->second;
    j.child_link = c->second;
    check_joint_values(j, what, where, warnings_);
    Link& child = links_[static_cast<size_t>(j.child_link)];
    if (child.parent_joint >= 0)
      throw ParseError(where, what + ": link '" + child.name + "' is already the child of joint '" +
                                  joints_[static_cast<size_t>(child.parent_joint)].joint.name +
                                  "'");
    child.parent_joint = static_cast<int>(i);
    links_[static_cast<size_t>(j.parent_link)].child_joints.push_back(static_cast<int>(i));
  }

  resolve_mimics(joints_, joint_by_name, warnings_);

  int root = -1;
  std::vector<int> topo = joints_from_root(links_, link_where_, joints_, root);

  model->links_ = std::move(links_);
  model->root_ = root;
  model->topo_joints_ = std::move(topo);
  model->joints_.reserve(joints_.size());
  for (auto& pj : joints_) model->joints_.push_back(std::move(pj.joint));
  // Positions are numbered in file order of the movable, non-mimic joints.
  for (size_t i = 0; i < model->joints_.size(); ++i) {
    Joint& j = model->joints_[i];
    if (j.is_movable() && !j.is_mimic()) {
      j.position_index = static_cast<int>(model->position_joints_.size());
      model->position_joints_.push_back(static_cast<int>(i));
    } else {
      j.position_index = -1;
    }
  }
  model->provenance_.warnings = std::move(warnings_);
  links_.clear();
  joints_.clear();
  link_where_.clear();
  return model;
}

}  // namespace armkit
