#pragma once
/// @file
/// The robot model: links, joints, limits, inertials and geometry. A model is built once (from
/// URDF, from a DH table, or in code with `RobotModelBuilder`), validated, and then shared
/// read-only as `std::shared_ptr<const RobotModel>`. Everything that changes during a computation
/// lives in a per-thread workspace of the layer that computes.

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "armkit/core/error.hpp"
#include "armkit/core/types.hpp"

namespace armkit {

/// Kinds of joint, as in URDF. `kContinuous` is a revolute joint without position limits.
enum class JointType { kRevolute, kContinuous, kPrismatic, kFixed };

/// Where a joint's acceleration limit came from (URDF has none).
enum class AccelerationSource { kDefault, kSidecar, kDhTable, kCode };

/// Limits of one joint. Units: rad, rad/s, rad/s², N·m for revolute joints; m, m/s, m/s², N for
/// prismatic ones.
struct JointLimits {
  double lower = 0.0;         ///< lowest position (rad or m); -inf for continuous joints
  double upper = 0.0;         ///< highest position (rad or m); +inf for continuous joints
  double velocity = 0.0;      ///< maximum speed (rad/s or m/s); 0 means "not given"
  double effort = 0.0;        ///< maximum torque or force (N·m or N); 0 means "not given"
  double acceleration = 0.0;  ///< maximum acceleration (rad/s² or m/s²)
  AccelerationSource acceleration_source = AccelerationSource::kDefault;
};

/// A mimic joint follows another: q = multiplier · q_master + offset.
struct Mimic {
  int master = -1;          ///< index of the master joint in `RobotModel::joints()`, -1 if none
  double multiplier = 1.0;  ///< dimensionless
  double offset = 0.0;      ///< rad or m
};

/// Shape of a piece of link geometry.
enum class GeometryType { kBox, kCylinder, kSphere, kMesh };

/// One visual or collision element, posed in its link's frame (or, in a scene, in its object's
/// frame). Build one with the factories, which check their arguments; loaders fill the fields.
struct Geometry {
  /// A box of full edge lengths `size` (m) centred on the origin of its pose `X_LG`.
  /// @throws InvalidArgument unless every edge is positive, finite and at most 1000 m, and X_LG is
  /// finite.
  [[nodiscard]] static Geometry box(const Vec3& size, const Pose& X_LG = Pose::Identity());
  /// A cylinder of `radius` and `length` (m) along the z axis of `X_LG`, centred on its origin.
  /// @throws InvalidArgument unless both are positive, finite and at most 1000 m, and X_LG is
  /// finite.
  [[nodiscard]] static Geometry cylinder(double radius, double length,
                                         const Pose& X_LG = Pose::Identity());
  /// A sphere of `radius` (m) centred on the origin of `X_LG`.
  /// @throws InvalidArgument unless the radius is positive, finite and at most 1000 m, and X_LG is
  /// finite.
  [[nodiscard]] static Geometry sphere(double radius, const Pose& X_LG = Pose::Identity());
  /// The triangle mesh in `file` (STL, OBJ, DAE: what the collision layer reads), its vertices
  /// multiplied by `scale` per axis, posed at `X_LG`. A relative path is taken from the current
  /// folder; `mesh_path` holds it made absolute.
  /// @throws InvalidArgument for an empty path, a scale entry outside (0, 1000], or
  /// a non-finite X_LG; FileError when `file` is not an existing regular file.
  [[nodiscard]] static Geometry mesh(const std::filesystem::path& file,
                                     const Vec3& scale = Vec3::Ones(),
                                     const Pose& X_LG = Pose::Identity());

  GeometryType type = GeometryType::kBox;
  Pose X_LG = Pose::Identity();  ///< pose of the geometry in the link frame
  /// Box: full edge lengths x, y, z (m). Cylinder: (radius, length, 0) (m), axis along z.
  /// Sphere: (radius, 0, 0) (m). Mesh: unused.
  Vec3 size = Vec3::Zero();
  std::string mesh_uri;            ///< mesh: the filename as written in the source file
  std::string mesh_path;           ///< mesh: resolved absolute path ("" if unresolved)
  Vec3 mesh_scale = Vec3::Ones();  ///< mesh: per-axis scale (dimensionless)
  /// mesh: where the mesh is named ("robot.urdf:14"), for messages about the mesh file; "" when
  /// the geometry is made in code.
  std::string mesh_source;
};

/// Mass properties of a link.
struct Inertial {
  double mass = 0.0;            ///< kg
  Vec3 com = Vec3::Zero();      ///< centre of mass in the link frame (m)
  Mat3 inertia = Mat3::Zero();  ///< rotational inertia about the COM, link-frame axes (kg·m²)
};

/// A rigid body of the robot.
struct Link {
  std::string name;
  int parent_joint = -1;          ///< joint whose child this link is; -1 for the root
  std::vector<int> child_joints;  ///< joints whose parent this link is
  std::optional<Inertial> inertial;
  std::vector<Geometry> visuals;
  std::vector<Geometry> collisions;
};

/// A joint between two links. The child frame is X_PC(q) = X_PJ · motion(axis, q).
struct Joint {
  std::string name;
  JointType type = JointType::kFixed;
  int parent_link = -1;
  int child_link = -1;
  Pose X_PJ = Pose::Identity();  ///< joint frame in the parent link frame (URDF `origin`)
  Vec3 axis = Vec3::UnitZ();     ///< unit axis in the joint frame
  JointLimits limits;
  Mimic mimic;
  double damping = 0.0;   ///< viscous friction b (N·m·s/rad or N·s/m)
  double friction = 0.0;  ///< Coulomb friction (N·m or N)
  /// Index of this joint's value in a configuration vector; -1 for fixed and mimic joints.
  int position_index = -1;

  /// True for revolute, continuous and prismatic joints.
  [[nodiscard]] bool is_movable() const { return type != JointType::kFixed; }
  /// True when the joint's position comes from another joint.
  [[nodiscard]] bool is_mimic() const { return mimic.master >= 0; }
};

/// Where each element of a model came from, for diagnostics after loading.
struct ModelProvenance {
  std::string source_file;        ///< file the model was loaded from ("" if built in code)
  std::string acceleration_note;  ///< how acceleration limits were obtained, for output
  /// Things accepted but worth telling ("file:line: ..."): negative effort taken as "not given",
  /// a mimic on a fixed joint ignored, principal moments that break the triangle inequality, a
  /// point mass without rotational inertia.
  std::vector<std::string> warnings;
};

/// An immutable, validated robot description. Build it with `RobotModelBuilder` or a loader.
/// All member functions are const and thread-safe.
class RobotModel {
 public:
  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] const std::vector<Link>& links() const { return links_; }
  [[nodiscard]] const std::vector<Joint>& joints() const { return joints_; }
  [[nodiscard]] const Link& link(int i) const { return links_.at(static_cast<size_t>(i)); }
  [[nodiscard]] const Joint& joint(int i) const { return joints_.at(static_cast<size_t>(i)); }
  [[nodiscard]] int num_links() const { return static_cast<int>(links_.size()); }
  [[nodiscard]] int num_joints() const { return static_cast<int>(joints_.size()); }
  /// Index of the root link (the only link without a parent joint).
  [[nodiscard]] int root_link() const { return root_; }
  /// Joints ordered so that every joint comes after the joint of its parent link.
  [[nodiscard]] const std::vector<int>& topological_joints() const { return topo_joints_; }

  /// Number of independent positions: movable joints that are not mimics.
  [[nodiscard]] int num_positions() const { return static_cast<int>(position_joints_.size()); }
  /// Joint index for each entry of a configuration vector.
  [[nodiscard]] const std::vector<int>& position_joints() const { return position_joints_; }

  /// The link that carries `link` rigidly: up through fixed joints until a movable joint or the
  /// root. Links with the same rigid root never move against each other.
  [[nodiscard]] int rigid_root(int link) const;

  /// Link index by name, or nullopt.
  [[nodiscard]] std::optional<int> find_link(const std::string& name) const;
  /// Joint index by name, or nullopt.
  [[nodiscard]] std::optional<int> find_joint(const std::string& name) const;
  /// Link index by name. @throws InvalidArgument naming the model and listing nothing more.
  [[nodiscard]] int link_index(const std::string& name) const;
  /// Joint index by name. @throws InvalidArgument if there is no such joint.
  [[nodiscard]] int joint_index(const std::string& name) const;

  /// Lower and upper position limits of the configuration vector (rad or m; ±inf when continuous).
  [[nodiscard]] VecX lower_limits() const;
  [[nodiscard]] VecX upper_limits() const;
  /// A configuration in the middle of the limits (0 for continuous joints).
  [[nodiscard]] VecX neutral_configuration() const;
  /// Total mass of all links (kg).
  [[nodiscard]] double total_mass() const;

  [[nodiscard]] const ModelProvenance& provenance() const { return provenance_; }

 private:
  friend class RobotModelBuilder;
  RobotModel() = default;

  std::string name_;
  std::vector<Link> links_;
  std::vector<Joint> joints_;
  std::vector<int> topo_joints_;
  std::vector<int> position_joints_;
  int root_ = -1;
  ModelProvenance provenance_;
};

using RobotModelPtr = std::shared_ptr<const RobotModel>;

/// Assembles and validates a model. Locations given with each element are used in error messages.
class RobotModelBuilder {
 public:
  explicit RobotModelBuilder(std::string name, std::string source_file = {});

  /// Adds a link. `where` is used in errors about this link.
  void add_link(Link link, SourceLocation where = {});
  /// Adds a joint between two links named by `parent` and `child` (they may be added later).
  /// For a mimic joint, `mimic_master` names the master joint ("" otherwise).
  void add_joint(Joint joint, const std::string& parent, const std::string& child,
                 const std::string& mimic_master = {}, SourceLocation where = {});
  void set_acceleration_note(std::string note);
  /// A warning of the loader's, kept in `ModelProvenance::warnings` beside the builder's own.
  void add_warning(std::string warning);

  /// Checks everything and returns the model.
  /// @throws ParseError (with the element's location) for: duplicate names, unknown parent or child
  /// link, a cycle, no root or several roots, a link that is the child of two joints, NaN or inf,
  /// lower > upper, a zero axis, a negative acceleration limit, negative mass, an inertia with a
  /// negative principal moment (or a zero one beside non-zero ones), an unknown or chained mimic
  /// master. What is accepted with a warning is listed in `ModelProvenance::warnings`.
  [[nodiscard]] RobotModelPtr build();

 private:
  struct PendingJoint {
    Joint joint;
    std::string parent, child, mimic_master;
    SourceLocation where;
  };
  std::string name_;
  std::string source_file_;
  std::string acceleration_note_;
  std::vector<Link> links_;
  std::vector<SourceLocation> link_where_;
  std::vector<PendingJoint> joints_;
  std::vector<std::string> warnings_;
  std::vector<std::string> loader_warnings_;  // add_warning's, before the build's own
};

/// Name of a joint type as in URDF ("revolute", ...).
const char* to_string(JointType type);

}  // namespace armkit
