// Collision models, scenes and scene objects; motion planning to joints, poses and regions.

#include "armkit/collision/collision_scene.hpp"
#include "armkit/model/moveit_scene.hpp"
#include "armkit/model/srdf.hpp"
#include "armkit/planning/moveit_request.hpp"
#include "armkit/planning/planner.hpp"
#include "common.hpp"
#include "robot.hpp"
#include "scene.hpp"

namespace armkit::python {
namespace {

/// A planner and the scene it plans in (kept alive with it).
struct Planner {
  std::shared_ptr<CollisionScene> scene;
  std::unique_ptr<MotionPlanner> planner;
  std::mutex mutex;
};

py::dict plan_dict(const PlanResult& r, int n) {
  py::dict d;
  d["status"] = r.status;
  d["success"] = r.success();
  d["path"] = configurations_to_array(r.path, n);
  d["message"] = r.message;
  py::list pairs;
  for (const auto& p : r.collisions) pairs.append(py::make_tuple(p.first, p.second, p.with_scene));
  d["collisions"] = pairs;
  d["solve_s"] = r.solve_s;
  d["simplify_s"] = r.simplify_s;
  d["verify_s"] = r.verify_s;
  d["total_s"] = r.total_s;
  d["checks"] = r.checks;
  d["iterations"] = r.iterations;
  d["restarts"] = r.restarts;
  d["length"] = r.length;
  d["goal_index"] = r.goal_index;
  d["num_valid_goals"] = r.num_valid_goals;
  return d;
}

AllowedCollisionMatrix make_acm(const RobotModelPtr& model, const std::string& srdf,
                                const std::string& acm) {
  if (!srdf.empty()) return AllowedCollisionMatrix::from_srdf(*model, load_srdf(srdf));
  if (acm == "compute") return compute_acm(model);
  if (acm == "none") return AllowedCollisionMatrix(*model);
  throw InvalidArgument("CollisionModel: acm must be 'compute' or 'none', not '" + acm + "'");
}

/// Runs f(scene, context) on the scene's own context, under its lock and without the GIL.
template <typename F>
auto query(const Scene& s, F f) {
  py::gil_scoped_release release;
  std::lock_guard lock(*s.ctx_mutex);
  return f(*s.scene, *s.ctx);
}

}  // namespace

void bind_planning(py::module_& m) {
  py::enum_<GeometryType>(m, "GeometryType")
      .value("BOX", GeometryType::kBox)
      .value("CYLINDER", GeometryType::kCylinder)
      .value("SPHERE", GeometryType::kSphere)
      .value("MESH", GeometryType::kMesh);
  py::class_<Geometry>(m, "Geometry", "A box, cylinder, sphere or mesh posed in its frame.")
      .def_static(
          "box",
          [](const Vec3& size, const Array& pose) {
            return Geometry::box(size, pose_from_array(pose));
          },
          py::arg("size"), py::arg("pose") = pose_to_array(Pose::Identity()),
          "A box of full edge lengths `size` (m) centred at `pose`.")
      .def_static(
          "cylinder",
          [](double r, double l, const Array& pose) {
            return Geometry::cylinder(r, l, pose_from_array(pose));
          },
          py::arg("radius"), py::arg("length"), py::arg("pose") = pose_to_array(Pose::Identity()),
          "A cylinder (m) along the z axis of `pose`.")
      .def_static(
          "sphere",
          [](double r, const Array& pose) { return Geometry::sphere(r, pose_from_array(pose)); },
          py::arg("radius"), py::arg("pose") = pose_to_array(Pose::Identity()))
      .def_static(
          "mesh",
          [](const std::filesystem::path& f, const Vec3& scale, const Array& pose) {
            return Geometry::mesh(f, scale, pose_from_array(pose));
          },
          py::arg("file"), py::arg("scale") = Vec3::Ones(),
          py::arg("pose") = pose_to_array(Pose::Identity()),
          "The triangle mesh in `file` (STL, OBJ, DAE).")
      .def_readonly("type", &Geometry::type)
      .def_readonly("size", &Geometry::size)
      .def_readonly("mesh_path", &Geometry::mesh_path)
      .def_property_readonly("pose", [](const Geometry& g) { return pose_to_array(g.X_LG); });
  m.def(
      "shapes_touch",
      [](const Geometry& a, const Array& Xa, const Geometry& b, const Array& Xb) {
        return shapes_touch(a, pose_from_array(Xa), b, pose_from_array(Xb));
      },
      py::arg("a"), py::arg("pose_a"), py::arg("b"), py::arg("pose_b"),
      "Do two shapes at these poses touch (exact test)?");

  py::class_<SceneObjectDescription>(m, "SceneObject",
                                     "A scene object: an id, its frame in the world and its shapes "
                                     "(posed in the object frame).")
      .def(py::init([](const std::string& id, std::vector<Geometry> shapes, const Array& pose) {
             if (id.empty()) throw InvalidArgument("SceneObject: empty id");
             SceneObjectDescription o;
             o.id = id;
             o.shapes = std::move(shapes);
             o.X_WO = pose_from_array(pose);
             return o;
           }),
           py::arg("id"), py::arg("shapes"), py::arg("pose") = pose_to_array(Pose::Identity()))
      .def_readonly("id", &SceneObjectDescription::id)
      .def_readonly("shapes", &SceneObjectDescription::shapes)
      .def_property_readonly("pose",
                             [](const SceneObjectDescription& o) { return pose_to_array(o.X_WO); });
  m.def("load_moveit_scene", &load_moveit_scene, py::arg("file"));
  py::class_<PlanningSceneDescription>(m, "PlanningSceneDescription",
                                       "A MoveIt planning scene read from YAML.")
      .def_readonly("name", &PlanningSceneDescription::name)
      .def_readonly("objects", &PlanningSceneDescription::objects)
      .def_readonly("joint_positions", &PlanningSceneDescription::joint_positions)
      .def_readonly("allowed_pairs", &PlanningSceneDescription::allowed_pairs);

  py::class_<CollisionModel, std::shared_ptr<CollisionModel>>(
      m, "CollisionModel",
      "A robot's immutable collision geometry and allowed-collision matrix, shared by scenes.")
      .def(
          py::init(
              [](const Robot& r, const std::string& srdf, const std::string& acm, double padding) {
                py::gil_scoped_release release;
                CollisionOptions o;
                o.padding = padding;
                return std::make_shared<CollisionModel>(r.model, make_acm(r.model, srdf, acm), o);
              }),
          py::arg("robot"), py::arg("srdf") = "", py::arg("acm") = "compute",
          py::arg("padding") = 0.0,
          "The allowed pairs come from `srdf` when given, else are computed ('compute', cached) or "
          "none ('none'). `padding` (m) is the clearance that counts as contact.")
      .def_property_readonly("robot", [](const CollisionModel& c) { return Robot{c.robot_ptr()}; })
      .def_property_readonly("padding", [](const CollisionModel& c) { return c.options().padding; })
      .def_property_readonly("num_allowed_pairs",
                             [](const CollisionModel& c) { return c.acm().num_allowed(); });

  py::class_<Scene>(m, "CollisionScene",
                    "A robot, the objects around it and what it holds. Single queries use the "
                    "scene's context under the GIL; batched queries release it.")
      .def(py::init([](std::shared_ptr<CollisionModel> model) { return Scene(model); }),
           py::arg("model"))
      .def(
          "add_object", [](Scene& s, const SceneObjectDescription& o) { s.scene->add_object(o); },
          py::arg("object"))
      .def(
          "add_box",
          [](Scene& s, const std::string& id, const Vec3& size, const Array& pose) {
            s.scene->add_object(
                SceneObjectDescription::single(id, Geometry::box(size), pose_from_array(pose)));
          },
          py::arg("id"), py::arg("size"), py::arg("pose"),
          "A box of full edge lengths `size` (m) at `pose`.")
      .def(
          "add_sphere",
          [](Scene& s, const std::string& id, double radius, const Array& pose) {
            s.scene->add_object(SceneObjectDescription::single(id, Geometry::sphere(radius),
                                                               pose_from_array(pose)));
          },
          py::arg("id"), py::arg("radius"), py::arg("pose"))
      .def(
          "add_cylinder",
          [](Scene& s, const std::string& id, double radius, double length, const Array& pose) {
            s.scene->add_object(SceneObjectDescription::single(
                id, Geometry::cylinder(radius, length), pose_from_array(pose)));
          },
          py::arg("id"), py::arg("radius"), py::arg("length"), py::arg("pose"))
      .def(
          "add_moveit_scene",
          [](Scene& s, const std::filesystem::path& file) {
            s.scene->add_scene(load_moveit_scene(file));
          },
          py::arg("file"), py::call_guard<py::gil_scoped_release>(),
          "Adds every object of a MoveIt planning-scene YAML file.")
      .def(
          "remove_object", [](Scene& s, const std::string& id) { s.scene->remove_object(id); },
          py::arg("id"))
      .def(
          "attach_object",
          [](Scene& s, const SceneObjectDescription& o, const std::string& link, const Array& X_LO,
             const std::vector<std::string>& touch) {
            s.scene->attach_object(o, link, pose_from_array(X_LO), touch);
          },
          py::arg("object"), py::arg("link"), py::arg("pose_in_link"),
          py::arg("touch_links") = std::vector<std::string>{},
          "Attaches an object to a link (object frame `pose_in_link` in the link frame).")
      .def(
          "detach_object",
          [](Scene& s, const std::string& id, const Eigen::Ref<const VecX>& q) {
            s.scene->detach_object(id, q);
          },
          py::arg("id"), py::arg("q"))
      .def(
          "set_allowed",
          [](Scene& s, const std::string& a, const std::string& b, bool allowed) {
            s.scene->set_allowed(a, b, allowed);
          },
          py::arg("a"), py::arg("b"), py::arg("allowed") = true)
      .def(
          "object_pose",
          [](const Scene& s, const std::string& id) {
            return pose_to_array(s.scene->object_pose(id));
          },
          py::arg("id"))
      .def_property_readonly("object_ids", [](const Scene& s) { return s.scene->object_ids(); })
      .def_property_readonly("robot", [](const Scene& s) { return Robot{s.scene->model_ptr()}; })
      .def(
          "in_collision",
          [](const Scene& s, const Eigen::Ref<const VecX>& q) {
            return query(s, [&](const CollisionScene& w, CollisionContext& c) {
              return w.in_collision(c, q);
            });
          },
          py::arg("q"), "True if the robot at q (model configuration) touches itself or the scene.")
      .def(
          "in_collision_exact",
          [](const Scene& s, const Eigen::Ref<const VecX>& q) {
            return query(s, [&](const CollisionScene& w, CollisionContext& c) {
              return w.in_collision_exact(c, q);
            });
          },
          py::arg("q"))
      .def(
          "in_collision_batch",
          [](const Scene& s, const Array& q, bool exact) {
            const auto qs = configurations(q, "in_collision_batch");
            py::array_t<bool> out(static_cast<py::ssize_t>(qs.size()));
            bool* o = out.mutable_data();
            {
              py::gil_scoped_release release;
              CollisionContext ctx(*s.scene);
              for (size_t i = 0; i < qs.size(); ++i)
                o[i] = exact ? s.scene->in_collision_exact(ctx, qs[i])
                             : s.scene->in_collision(ctx, qs[i]);
            }
            return out;
          },
          py::arg("q"), py::arg("exact") = false, "in_collision for each row of an (N, n) array.")
      .def(
          "motion_free",
          [](const Scene& s, const Eigen::Ref<const VecX>& a, const Eigen::Ref<const VecX>& b) {
            return query(s, [&](const CollisionScene& w, CollisionContext& c) {
              return w.motion_free(c, a, b);
            });
          },
          py::arg("q_a"), py::arg("q_b"))
      .def(
          "colliding_pairs",
          [](const Scene& s, const Eigen::Ref<const VecX>& q) {
            std::vector<std::tuple<std::string, std::string, bool>> out;
            for (const auto& p : query(s, [&](const CollisionScene&w, CollisionContext&c) {
                   return w.colliding_pairs(c, q);
                 }))
              out.emplace_back(p.first, p.second, p.with_scene);
            return out;
          },
          py::arg("q"), "Every colliding pair (first, second, with_scene) at q.")
      .def(
          "clearance",
          [](const Scene& s, const Eigen::Ref<const VecX>& q) {
            return query(s, [&](const CollisionScene& w, CollisionContext& c) {
              return w.scene_clearance(c, q);
            });
          },
          py::arg("q"), "Smallest distance (m) between the robot and the scene at q.")
      .def_property_readonly("checks", [](const Scene& s) {
        std::lock_guard lock(*s.ctx_mutex);
        return s.ctx->checks();
      });

  py::class_<PlanningGroup>(m, "PlanningGroup", "The configuration entries a planner moves.")
      .def_readonly("name", &PlanningGroup::name)
      .def_readonly("positions", &PlanningGroup::positions)
      .def_static(
          "all", [](const Robot& r) { return PlanningGroup::all(*r.model); }, py::arg("robot"))
      .def_static(
          "from_chain",
          [](const Robot& r, const std::string& base, const std::string& tip) {
            return PlanningGroup::from_chain(*r.model, base, tip);
          },
          py::arg("robot"), py::arg("base"), py::arg("tip"))
      .def_static(
          "from_srdf",
          [](const Robot& r, const std::filesystem::path& srdf, const std::string& name) {
            return PlanningGroup::from_srdf(*r.model, load_srdf(srdf), name);
          },
          py::arg("robot"), py::arg("srdf"), py::arg("name"));

  py::enum_<PlanStatus>(m, "PlanStatus")
      .value("SUCCESS", PlanStatus::kSuccess)
      .value("TIMEOUT", PlanStatus::kTimeout)
      .value("INVALID_START", PlanStatus::kInvalidStart)
      .value("INVALID_GOAL", PlanStatus::kInvalidGoal)
      .value("INFEASIBLE", PlanStatus::kInfeasible);
  m.def("planner_names", &planner_names);

  py::class_<PlannerSettings>(m, "PlannerSettings",
                              "How to plan (planner, budget, resolutions, seed).")
      .def(py::init([](const std::string& planner, const std::map<std::string, std::string>& params,
                       double time_limit_s, double resolution_rad, double coarse_resolution_rad,
                       std::optional<std::uint64_t> seed, std::uint64_t max_iterations,
                       bool simplify, bool conservative_search, double ompl_segment_fraction) {
             PlannerSettings s;
             s.planner = planner;
             s.params = params;
             s.time_limit_s = time_limit_s;
             s.resolution_rad = resolution_rad;
             s.coarse_resolution_rad = coarse_resolution_rad;
             s.seed = seed;
             s.max_iterations = max_iterations;
             s.simplify = simplify;
             s.conservative_search = conservative_search;
             s.ompl_segment_fraction = ompl_segment_fraction;
             return s;
           }),
           py::arg("planner") = "armkit", py::arg("params") = std::map<std::string, std::string>{},
           py::arg("time_limit_s") = 1.0, py::arg("resolution_rad") = 0.01,
           py::arg("coarse_resolution_rad") = 0.05, py::arg("seed") = py::none(),
           py::arg("max_iterations") = 200000, py::arg("simplify") = true,
           py::arg("conservative_search") = true, py::arg("ompl_segment_fraction") = 0.0)
      .def_readwrite("planner", &PlannerSettings::planner)
      .def_readwrite("params", &PlannerSettings::params)
      .def_readwrite("time_limit_s", &PlannerSettings::time_limit_s)
      .def_readwrite("resolution_rad", &PlannerSettings::resolution_rad)
      .def_readwrite("coarse_resolution_rad", &PlannerSettings::coarse_resolution_rad)
      .def_readwrite("seed", &PlannerSettings::seed)
      .def_readwrite("max_iterations", &PlannerSettings::max_iterations)
      .def_readwrite("simplify", &PlannerSettings::simplify)
      .def_readwrite("conservative_search", &PlannerSettings::conservative_search)
      .def_readwrite("ompl_segment_fraction", &PlannerSettings::ompl_segment_fraction);

  py::class_<Planner>(m, "MotionPlanner",
                      "Plans in a scene (which it keeps alive) for a group; every call releases "
                      "the GIL. Results are dicts: status, success, path (N, n), message, "
                      "collisions, times (s), checks, iterations, restarts, length, goal_index.")
      .def(py::init([](const Scene& s, std::optional<PlanningGroup> group) {
             auto p = std::make_unique<Planner>();
             p->scene = s.scene;
             p->planner =
                 std::make_unique<MotionPlanner>(*s.scene, group ? *group : PlanningGroup{});
             return p;
           }),
           py::arg("scene"), py::arg("group") = py::none())
      .def(
          "plan",
          [](Planner& p, const VecX& start, const Array& goals, const PlannerSettings& settings) {
            const auto g = configurations(goals, "plan goals");
            PlanResult r;
            {
              py::gil_scoped_release release;
              std::lock_guard lock(p.mutex);
              r = p.planner->plan(start, g, settings);
            }
            return plan_dict(r, static_cast<int>(start.size()));
          },
          py::arg("start"), py::arg("goals"), py::arg("settings") = PlannerSettings{},
          "Plans from `start` to a goal (n,) or any of goals (k, n) (model configurations).")
      .def(
          "plan_to_pose",
          [](Planner& p, const VecX& start, const Chain& chain, const Array& pose,
             const PlannerSettings& settings, int max_ik) {
            const Pose X = pose_from_array(pose);
            PlanResult r;
            {
              py::gil_scoped_release release;
              std::lock_guard lock(p.mutex);
              r = p.planner->plan_to_pose(start, chain.chain, X, settings, max_ik);
            }
            return plan_dict(r, static_cast<int>(start.size()));
          },
          py::arg("start"), py::arg("chain"), py::arg("pose"),
          py::arg("settings") = PlannerSettings{}, py::arg("max_ik_solutions") = 8,
          "Plans to a tool pose (chain base frame).")
      .def(
          "plan_to_region",
          [](Planner& p, const VecX& start, const Chain& chain, const Array& center,
             const Vec3& half_extents, double rot_tol, const PlannerSettings& settings,
             int max_goals) {
            PoseRegion region{pose_from_array(center), half_extents, rot_tol};
            PlanResult r;
            {
              py::gil_scoped_release release;
              std::lock_guard lock(p.mutex);
              r = p.planner->plan_to_region(start, chain.chain, region, settings, max_goals);
            }
            return plan_dict(r, static_cast<int>(start.size()));
          },
          py::arg("start"), py::arg("chain"), py::arg("center"), py::arg("half_extents"),
          py::arg("rotation_tolerance"), py::arg("settings") = PlannerSettings{},
          py::arg("max_goals") = 8,
          "Plans to any tool pose in a box of positions (half extents in the centre frame, m) "
          "around `center` within `rotation_tolerance` (rad) of its orientation.")
      .def(
          "plan_cartesian",
          [](Planner& p, const VecX& start, const Chain& chain, const Array& pose, double step_m,
             double step_rad, double max_joint_jump, double resolution_rad) {
            const Pose X = pose_from_array(pose);
            CartesianSettings cs;
            cs.step_m = step_m;
            cs.step_rad = step_rad;
            cs.max_joint_jump = max_joint_jump;
            cs.resolution_rad = resolution_rad;
            CartesianResult r;
            {
              py::gil_scoped_release release;
              std::lock_guard lock(p.mutex);
              r = p.planner->plan_cartesian(start, chain.chain, X, cs);
            }
            py::dict d;
            d["status"] = r.status;
            d["success"] = r.success();
            d["path"] = configurations_to_array(r.path, static_cast<int>(start.size()));
            d["fraction"] = r.fraction;
            d["message"] = r.message;
            return d;
          },
          py::arg("start"), py::arg("chain"), py::arg("pose"), py::arg("step_m") = 0.005,
          py::arg("step_rad") = 0.05, py::arg("max_joint_jump") = 0.2,
          py::arg("resolution_rad") = 0.01, "Moves the tool along the straight line to `pose`.")
      .def(
          "motion_valid",
          [](Planner& p, const VecX& a, const VecX& b, double res) {
            py::gil_scoped_release release;
            std::lock_guard lock(p.mutex);
            return p.planner->motion_valid(a, b, res);
          },
          py::arg("a"), py::arg("b"), py::arg("resolution") = 0.01)
      .def(
          "path_valid_exact",
          [](Planner& p, const Array& path, double res) {
            const auto qs = configurations(path, "path_valid_exact");
            int bad = -1;
            bool ok = false;
            {
              py::gil_scoped_release release;
              std::lock_guard lock(p.mutex);
              ok = p.planner->path_valid_exact(qs, res, &bad);
            }
            return py::make_tuple(ok, bad);
          },
          py::arg("path"), py::arg("resolution") = 0.01,
          "(valid, first bad segment or -1) of a path checked with exact geometry.")
      .def_property_readonly("checks", [](const Planner& p) { return p.planner->checks(); });

  m.def(
      "path_length",
      [](const Array& path) { return path_length(configurations(path, "path_length")); },
      py::arg("path"), "Sum of the Euclidean joint-space lengths of a path's segments (rad).");
  m.def(
      "interpolate_path",
      [](const Array& path, double step) {
        const auto qs = configurations(path, "interpolate_path");
        return configurations_to_array(interpolate_path(qs, step),
                                       qs.empty() ? 0 : static_cast<int>(qs[0].size()));
      },
      py::arg("path"), py::arg("step"));
}

}  // namespace armkit::python
