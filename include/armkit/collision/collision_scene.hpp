#pragma once
/// @file
/// Collision checking of a robot against itself and a scene. The only layer that sees FCL and
/// assimp; none of their types appear here.
///
/// A `CollisionScene` is what changes between queries: the scene objects, the objects the robot
/// holds and the pairs allowed to touch. It is made from a shared, immutable `CollisionModel`
/// (collision_model.hpp) and owned by its caller (a task, a benchmark problem); any number of
/// scenes share one model. It is queried through `const` member functions with a per-thread
/// `CollisionContext` (which holds every buffer): queries on one scene from several threads,
/// each with its own context, are safe. Adding, removing, attaching or detaching objects is not a
/// query: the scene's owner does it while no other thread queries the scene.
///
/// Two ways to the same answer: `in_collision` first tests conservative bounding spheres (every
/// sphere set contains its geometry, so "no sphere touches" proves "no contact") and runs the exact
/// FCL test only on the pairs whose spheres touch; `in_collision_exact` runs the exact test on
/// every pair that is checked. Both give the same result; the tests hold them to it. Self pairs
/// the model has grids for are skipped wherever a proven cell holds the configuration.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "armkit/collision/acm.hpp"
#include "armkit/collision/collision_model.hpp"
#include "armkit/core/types.hpp"
#include "armkit/model/moveit_scene.hpp"
#include "armkit/model/robot_model.hpp"

namespace armkit {

/// One colliding pair, for reports ("link 'forearm_link' with object 'shelf'").
struct CollisionPair {
  std::string first;   ///< a robot link or held object
  std::string second;  ///< a robot link, a held object or a scene object
  bool with_scene = false;
};

class CollisionScene;

/// Per-thread scratch space for queries (link poses, counters): on one scene, or on several
/// scenes of one robot model one after the other (a query on a scene of another robot throws
/// InvalidArgument).
class CollisionContext {
 public:
  explicit CollisionContext(const CollisionScene& scene);
  ~CollisionContext();
  CollisionContext(CollisionContext&&) noexcept;
  CollisionContext& operator=(CollisionContext&&) noexcept;
  CollisionContext(const CollisionContext&) = delete;
  CollisionContext& operator=(const CollisionContext&) = delete;

  /// Number of state checks made with this context.
  [[nodiscard]] std::uint64_t checks() const;
  /// Number of exact tests they needed: FCL pair tests, and the leaves whose triangles were
  /// tested against a box or a ball.
  [[nodiscard]] std::uint64_t exact_tests() const;
  /// Number of self-pair tests skipped because a proven cell of the pair's grid held the
  /// configuration (see CollisionModel).
  [[nodiscard]] std::uint64_t grid_skips() const;
  /// Number of `motion_free` queries among the checks.
  [[nodiscard]] std::uint64_t motion_checks() const;

  struct Impl;  ///< defined in the implementation
  /// The scratch space itself, for the collision layer's own queries (certified_motion.hpp).
  [[nodiscard]] Impl& impl() { return *impl_; }

 private:
  friend class CollisionScene;
  std::unique_ptr<Impl> impl_;
};

/// A robot, the scene around it and what it holds.
class CollisionScene {
 public:
  /// An empty scene around the model's robot, with the model's allowed-collision matrix.
  /// @throws InvalidArgument for no model.
  explicit CollisionScene(CollisionModelPtr model);
  ~CollisionScene();
  CollisionScene(const CollisionScene&) = delete;
  CollisionScene& operator=(const CollisionScene&) = delete;

  /// Adds a scene object (its shapes posed in the world).
  /// @throws InvalidArgument for a duplicate id or an empty object; FileError/ParseError for a
  /// mesh.
  void add_object(const SceneObjectDescription& object);
  /// Adds every object of a planning scene and allows the scene ACM's pairs that name links or
  /// objects of this scene.
  void add_scene(const PlanningSceneDescription& scene);
  /// Removes a scene object or a held one. @throws InvalidArgument if there is none by that id.
  void remove_object(const std::string& id);
  /// Attaches an object to a link: it then moves with the link and is checked against the scene and
  /// the robot, except the link and `touch_links` (a gripper's fingers). `X_LO` is the object frame
  /// in the link frame; the object's shapes keep their poses in the object frame.
  /// @throws InvalidArgument for an unknown link or a duplicate id.
  void attach_object(const SceneObjectDescription& object, const std::string& link,
                     const Pose& X_LO, const std::vector<std::string>& touch_links = {});
  /// Turns a held object back into a scene object at the pose it has for configuration q.
  void detach_object(const std::string& id, const Eigen::Ref<const VecX>& q);
  /// Allows (or forbids again) contact between two named things: links, scene or held objects.
  /// Two links: the matrix entry; anything else: by name.
  void set_allowed(const std::string& a, const std::string& b, bool allowed);
  /// The pose of a scene object (its frame in the world). @throws InvalidArgument if none.
  [[nodiscard]] Pose object_pose(const std::string& id) const;

  /// The robot model (the collision model's robot).
  [[nodiscard]] const RobotModel& model() const { return model_->robot(); }
  [[nodiscard]] const RobotModelPtr& model_ptr() const { return model_->robot_ptr(); }
  /// The shared collision model this scene was made from.
  [[nodiscard]] const CollisionModel& collision_model() const { return *model_; }
  [[nodiscard]] const CollisionModelPtr& collision_model_ptr() const { return model_; }
  /// The model's matrix with this scene's changes (`add_scene`, `set_allowed`).
  [[nodiscard]] const AllowedCollisionMatrix& acm() const { return acm_; }
  [[nodiscard]] const CollisionOptions& options() const { return model_->options(); }
  /// Ids of the scene objects, then of the held ones.
  [[nodiscard]] std::vector<std::string> object_ids() const;

  /// True if the robot at q (size model().num_positions()) touches itself, the scene or a held
  /// object closer than the padding. Fast path: bounding spheres first.
  [[nodiscard]] bool in_collision(CollisionContext& ctx, const Eigen::Ref<const VecX>& q) const;
  /// The sphere trees' answer alone: false proves q free (as `in_collision` would say); true
  /// where q collides and also wherever a leaf (a ball of at most 3 mm) touches a scene shape or
  /// another geometry's leaf, without contact: the first touching leaf answers. For a search,
  /// which may pass up a free state but must not accept a colliding one: it skips the leaves'
  /// triangle tests and FCL, and stops a descent at its first touching leaf.
  [[nodiscard]] bool in_collision_conservative(CollisionContext& ctx,
                                               const Eigen::Ref<const VecX>& q) const;
  /// True proves every configuration of the straight segment q_a → q_b free (as `in_collision`
  /// would find each): the sphere trees at the segment's middle, each node grown by how far the
  /// joints can move it within the segment, touch nothing. False proves nothing: the segment may
  /// still be free (it is too long, or passes close to something). Costs about one check, and
  /// counts as one.
  [[nodiscard]] bool motion_free(CollisionContext& ctx, const Eigen::Ref<const VecX>& q_a,
                                 const Eigen::Ref<const VecX>& q_b) const;
  /// Same answer as `in_collision`, every checked pair tested with exact geometry (the strict
  /// check).
  [[nodiscard]] bool in_collision_exact(CollisionContext& ctx,
                                        const Eigen::Ref<const VecX>& q) const;
  /// Every colliding pair at q (exact geometry), for messages.
  [[nodiscard]] std::vector<CollisionPair> colliding_pairs(CollisionContext& ctx,
                                                           const Eigen::Ref<const VecX>& q) const;
  /// Smallest distance (m) between the robot (and held objects) and the scene at q, exact
  /// geometry; 0 when touching or penetrating. +inf with an empty scene.
  [[nodiscard]] double scene_clearance(CollisionContext& ctx,
                                       const Eigen::Ref<const VecX>& q) const;

  /// Internal data (defined in the implementation).
  struct Data;
  [[nodiscard]] const Data& data() const { return *data_; }

 private:
  /// in_collision, or with `conservative` in_collision_conservative.
  bool sphere_check(CollisionContext& ctx, const Eigen::Ref<const VecX>& q,
                    bool conservative) const;

  CollisionModelPtr model_;
  AllowedCollisionMatrix acm_;
  std::unique_ptr<Data> data_;
};

/// Do two shapes, placed at X_Wa and X_Wb, touch (exact FCL test; primitives are solids, meshes
/// are surfaces)? Their own `X_LG` is not applied. A mesh is read from its file on every call.
/// @throws FileError or ParseError for a mesh that cannot be read.
bool shapes_touch(const Geometry& a, const Pose& X_Wa, const Geometry& b, const Pose& X_Wb);

}  // namespace armkit
