// Time parameterisation and trajectory export; scenario planning (armkit::task), plan files and
// execution on the simulated arm.

#include "armkit/execution/rig.hpp"
#include "armkit/plan/plan_io.hpp"
#include "armkit/planning/timed_path.hpp"
#include "armkit/task/pick_place.hpp"
#include "armkit/task/scenario.hpp"
#include "armkit/trajectory/time_parameterization.hpp"
#include "armkit/trajectory/trajectory_io.hpp"
#include "common.hpp"
#include "scene.hpp"

namespace armkit::python {
namespace {

Array transposed(const MatX& M) {  // dof × n → (n, dof)
  Array out({M.cols(), M.rows()});
  double* d = out.mutable_data();
  for (Eigen::Index j = 0; j < M.cols(); ++j)
    for (Eigen::Index i = 0; i < M.rows(); ++i) d[j * M.rows() + i] = M(i, j);
  return out;
}

/// (n, dof) waypoints → dof × n.
MatX waypoint_matrix(const Array& a) {
  if (a.ndim() != 2) throw InvalidArgument("waypoints: expected an (n, dof) array");
  MatX W(a.shape(1), a.shape(0));
  for (py::ssize_t j = 0; j < a.shape(0); ++j)
    for (py::ssize_t i = 0; i < a.shape(1); ++i) W(i, j) = a.data()[j * a.shape(1) + i];
  return W;
}

py::dict timing_dict(const TimingResult& r) {
  py::dict d;
  d["status"] = std::string(to_string(r.status));
  d["ok"] = r.ok();
  d["trajectory"] = r.trajectory;
  const TimingDiagnostics& g = r.diagnostics;
  d["diagnostics"] =
      py::dict(py::arg("iterations") = g.iterations, py::arg("evaluations") = g.evaluations,
               py::arg("elapsed") = g.elapsed, py::arg("initial_duration") = g.initial_duration,
               py::arg("max_violation") = g.max_violation,
               py::arg("feasibility_scale") = g.feasibility_scale,
               py::arg("path_deviation") = g.path_deviation,
               py::arg("removed_duplicates") = g.removed_duplicates,
               py::arg("num_knots") = g.num_knots, py::arg("message") = g.message);
  return d;
}

TimingSettings timing_settings(double v, double a, double j) {
  TimingSettings s;
  s.velocity_scaling = v;
  s.acceleration_scaling = a;
  s.jerk_scaling = j;
  return s;
}

py::dict segment_dict(const PlanSegment& s) {
  py::dict d;
  d["kind"] = std::string(to_string(s.kind));
  d["task"] = s.task;
  d["object"] = s.object;
  d["held"] = s.held;
  d["gap"] = s.gap;
  d["trajectory"] = s.trajectory;
  d["planning_s"] = s.planning_s;
  const char* ev[] = {"none", "close", "open"};
  d["event"] = py::dict(py::arg("type") = ev[static_cast<int>(s.event.type)],
                        py::arg("object") = s.event.object, py::arg("link") = s.event.link,
                        py::arg("mass") = s.event.mass, py::arg("gap") = s.event.gap);
  return d;
}

void bind_trajectory_types(py::module_& m) {
  py::class_<TrajectoryLimits>(m, "TrajectoryLimits",
                               "Per-joint velocity, acceleration and optional jerk limits.")
      .def(py::init([](const VecX& v, const VecX& a, std::optional<VecX> j,
                       std::vector<std::string> names) {
             TrajectoryLimits l;
             l.velocity = v;
             l.acceleration = a;
             if (j) l.jerk = *j;
             l.joint_names = std::move(names);
             return l;
           }),
           py::arg("velocity"), py::arg("acceleration"), py::arg("jerk") = py::none(),
           py::arg("joint_names") = std::vector<std::string>{})
      .def_readwrite("velocity", &TrajectoryLimits::velocity)
      .def_readwrite("acceleration", &TrajectoryLimits::acceleration)
      .def_readwrite("jerk", &TrajectoryLimits::jerk)
      .def_readwrite("joint_names", &TrajectoryLimits::joint_names)
      .def_property_readonly("dof", &TrajectoryLimits::dof);
  m.def(
      "limits_from_chain", [](const Chain& c) { return limits_from_chain(*c.chain); },
      py::arg("chain"));

  py::class_<CubicTrajectory>(m, "Trajectory", "A piecewise-cubic joint trajectory.")
      .def_property_readonly("dof", &CubicTrajectory::dof)
      .def_property_readonly("duration", &CubicTrajectory::duration, "s")
      .def_property_readonly("num_knots", &CubicTrajectory::num_knots)
      .def_property_readonly("num_segments", &CubicTrajectory::num_segments)
      .def_property_readonly("knot_times", &CubicTrajectory::knot_times)
      .def_property_readonly("coefficients", &CubicTrajectory::coefficients,
                             "dof x 4K, column 4k+p = a_p of segment k")
      .def_property_readonly("joint_names", &CubicTrajectory::joint_names)
      .def("position_at", py::overload_cast<double>(&CubicTrajectory::position_at, py::const_),
           py::arg("t"))
      .def(
          "evaluate",
          [](const CubicTrajectory& t, double time) {
            VecX q(t.dof()), qd(t.dof()), qdd(t.dof());
            t.evaluate(time, q, qd, qdd);
            return py::make_tuple(q, qd, qdd);
          },
          py::arg("t"), "(position, velocity, acceleration) at time t (s).")
      .def(
          "sample",
          [](const CubicTrajectory& t, double rate) {
            SampledTrajectory s;
            {
              py::gil_scoped_release release;
              s = t.sample(rate);
            }
            return py::dict(py::arg("time") = s.time, py::arg("position") = transposed(s.position),
                            py::arg("velocity") = transposed(s.velocity),
                            py::arg("acceleration") = transposed(s.acceleration));
          },
          py::arg("rate_hz"), "Samples (time (n,), position/velocity/acceleration (n, dof)).")
      .def(
          "to_json",
          [](const CubicTrajectory& t, std::optional<TrajectoryLimits> l) {
            return to_trajectory_json(t, l ? *l : TrajectoryLimits{});
          },
          py::arg("limits") = py::none(), "armkit's trajectory JSON text.")
      .def("to_ros_yaml", &to_joint_trajectory_yaml,
           "A trajectory_msgs/JointTrajectory message as YAML.")
      .def("to_csv", &to_trajectory_csv, py::arg("rate_hz") = 0.0,
           "CSV: one row per knot (rate 0) or samples at rate_hz.")
      .def(
          "write_json",
          [](const CubicTrajectory& t, const std::filesystem::path& f,
             std::optional<TrajectoryLimits> l) {
            write_trajectory_json(f, t, l ? *l : TrajectoryLimits{});
          },
          py::arg("file"), py::arg("limits") = py::none());
  m.def(
      "read_trajectory_json",
      [](const std::filesystem::path& f) {
        TrajectoryFile t = read_trajectory_json(f);
        return py::make_tuple(t.trajectory, t.limits);
      },
      py::arg("file"), "(trajectory, limits) of an armkit trajectory file.");
  m.def(
      "trajectory_from_json",
      [](const std::string& text, const std::string& name) {
        TrajectoryFile t = trajectory_from_json(text, name);
        return py::make_tuple(t.trajectory, t.limits);
      },
      py::arg("text"), py::arg("source_name") = "<string>");
  m.def("time_parameterizer_names", &time_parameterizer_names);
  m.def("max_limit_violation", &max_limit_violation, py::arg("trajectory"), py::arg("limits"));
}

}  // namespace

void bind_trajectory(py::module_& m) {
  bind_trajectory_types(m);
  m.def(
      "time_parameterize",
      [](const Array& waypoints, const TrajectoryLimits& limits, const std::string& method,
         double v, double a, double j) {
        const MatX W = waypoint_matrix(waypoints);
        TimingResult r;
        {
          py::gil_scoped_release release;
          r = make_time_parameterizer(method)->compute(W, limits, timing_settings(v, a, j));
        }
        return timing_dict(r);
      },
      py::arg("waypoints"), py::arg("limits"), py::arg("method") = "armkit",
      py::arg("velocity_scaling") = 1.0, py::arg("acceleration_scaling") = 1.0,
      py::arg("jerk_scaling") = 1.0,
      "Times waypoints (n, dof) from rest to rest. Returns a dict: status, ok, trajectory, "
      "diagnostics.");
  m.def(
      "time_path",
      [](const Array& path, const PlanningGroup& group, std::optional<TrajectoryLimits> limits,
         std::optional<Scene> scene, const std::string& parameterizer, double v, double a,
         double resolution, int max_rounds) {
        const auto qs = configurations(path, "time_path");
        TimedPathSettings s;
        s.parameterizer = parameterizer;
        s.timing = timing_settings(v, a, 1.0);
        s.resolution_rad = resolution;
        s.max_rounds = max_rounds;
        if (!limits && !scene)
          throw InvalidArgument("time_path: give the limits, or a scene (its robot's limits)");
        py::dict d;
        if (scene) {
          const TrajectoryLimits l = limits ? *limits : group_limits(scene->scene->model(), group);
          TimedPathResult r;
          {
            py::gil_scoped_release release;
            r = time_path(*scene->scene, group, qs, l, s);
          }
          d = timing_dict(r.timing);
          d["collision_free"] = r.collision_free;
          d["inserted"] = r.inserted;
          d["rounds"] = r.rounds;
          d["message"] = r.message;
          d["waypoints"] =
              configurations_to_array(r.waypoints, qs.empty() ? 0 : static_cast<int>(qs[0].size()));
        } else {
          TimingResult r;
          {
            py::gil_scoped_release release;
            r = time_path(group, qs, *limits, s);
          }
          d = timing_dict(r);
        }
        return d;
      },
      py::arg("path"), py::arg("group"), py::arg("limits") = py::none(),
      py::arg("scene") = py::none(), py::arg("parameterizer") = "armkit",
      py::arg("velocity_scaling") = 1.0, py::arg("acceleration_scaling") = 1.0,
      py::arg("resolution_rad") = 0.01, py::arg("max_rounds") = 8,
      "Times a planned path (N, n model configurations; the group's entries vary). With a scene "
      "the timed curve is checked in it and densified where it touches (collision_free, "
      "inserted, rounds, message, waypoints in the result); limits default to the model's.");
}

void bind_task(py::module_& m) {
  py::class_<Scenario>(m, "Scenario", "A pick-and-place scenario read from YAML.")
      .def_readonly("name", &Scenario::name)
      .def_readonly("source_file", &Scenario::source_file)
      .def_readonly("robot", &Scenario::robot)
      .def_readonly("robot_file", &Scenario::robot_file)
      .def_readonly("tip", &Scenario::tip)
      .def_readonly("planner", &Scenario::planner)
      .def_readonly("seed", &Scenario::seed)
      .def_readonly("time_limit_s", &Scenario::time_limit_s)
      .def_property_readonly("num_tasks", [](const Scenario& s) { return s.tasks.size(); })
      .def_property_readonly("objects", [](const Scenario& s) {
        std::vector<std::string> out;
        for (const auto& o : s.objects) out.push_back(o.id);
        return out;
      });
  m.def("load_scenario", &load_scenario, py::arg("file"), py::call_guard<py::gil_scoped_release>());
  m.def(
      "check_scenario",
      [](const std::filesystem::path& file) { return check_scenario(file, nullptr); },
      py::arg("file"), py::call_guard<py::gil_scoped_release>(),
      "Every problem of a scenario file (\"file:line:column: message\"); empty when all is well.");

  py::class_<Plan>(m, "Plan", "A planned job: timed segments, gripper events, outcome, metadata.")
      .def_readonly("success", &Plan::success)
      .def_readonly("validation", &Plan::validation)
      .def_readonly("source", &Plan::source)
      .def_readonly("robot_file", &Plan::robot_file)
      .def_readonly("base_link", &Plan::base_link)
      .def_readonly("tip_link", &Plan::tip_link)
      .def_readonly("joint_names", &Plan::joint_names)
      .def_readonly("seed", &Plan::seed)
      .def_readonly("setup_s", &Plan::setup_s)
      .def_readonly("planning_s", &Plan::planning_s)
      .def_readonly("validation_s", &Plan::validation_s)
      .def_readonly("motion_s", &Plan::motion_s)
      .def_readonly("path_length", &Plan::path_length)
      .def_readonly("stage_s", &Plan::stage_s)
      .def_property_readonly("failure",
                             [](const Plan& p) -> py::object {
                               if (!p.failure) return py::none();
                               return py::dict(py::arg("task") = p.failure->task,
                                               py::arg("object") = p.failure->object,
                                               py::arg("stage") = p.failure->stage,
                                               py::arg("reason") = p.failure->reason);
                             })
      .def_property_readonly("segments",
                             [](const Plan& p) {
                               py::list out;
                               for (const auto& s : p.segments) out.append(segment_dict(s));
                               return out;
                             })
      .def("to_json", &plan_to_json, "The plan as \"armkit_plan\" JSON text.")
      .def(
          "write", [](const Plan& p, const std::filesystem::path& f) { write_plan_file(f, p); },
          py::arg("file"));
  m.def("read_plan", &read_plan_file, py::arg("file"));
  m.def("plan_from_json", &plan_from_json, py::arg("text"), py::arg("source") = "<string>");
  m.def(
      "plan_scenario",
      [](const Scenario& s, std::optional<std::uint64_t> seed, std::optional<std::string> planner,
         bool validate) {
        ScenarioPlanOptions o;
        o.seed = seed;
        o.planner = planner;
        o.validate = validate;
        return plan_scenario(s, o);
      },
      py::arg("scenario"), py::arg("seed") = py::none(), py::arg("planner") = py::none(),
      py::arg("validate") = true, py::call_guard<py::gil_scoped_release>(),
      "Plans a scenario (grasps, IK, transits, straight motions, timing) and, with `validate`, "
      "checks it independently.");
  m.def("validate_plan", &validate_plan, py::arg("scenario"), py::arg("plan"),
        py::call_guard<py::gil_scoped_release>(),
        "\"\" when the plan passes the independent check.");

  m.def(
      "execute",
      [](const Plan& plan, const std::string& driver, const std::string& controller,
         std::optional<std::uint64_t> noise_seed, double velocity_margin, const std::string& port,
         const std::filesystem::path& firmware, std::optional<double> payload_kg) {
        RigSettings rs;
        rs.driver = rig_driver_from_string(driver);
        rs.controller = controller_kind_from_string(controller);
        rs.noise_seed = noise_seed;
        rs.velocity_margin = velocity_margin;
        rs.port = port;
        rs.firmware = firmware;
        ExecutorSettings es;
        es.payload_kg = payload_kg;
        std::string json;
        {
          py::gil_scoped_release release;
          ExecutionRig rig = make_rig(plan, rs);
          json = report_to_json(execute(plan, rig, es));
        }
        return py::module_::import("json").attr("loads")(json);
      },
      py::arg("plan"), py::arg("driver") = "sim", py::arg("controller") = "hybrid",
      py::arg("noise_seed") = py::none(), py::arg("velocity_margin") = 1.25, py::arg("port") = "",
      py::arg("firmware") = "", py::arg("payload_kg") = py::none(),
      "Executes a plan on a rig ('sim': the simulated arm; 'serial'; 'emulator') and returns the "
      "execution report (format armkit_execution) as a dict.");
}

}  // namespace armkit::python
