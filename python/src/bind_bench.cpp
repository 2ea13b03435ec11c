// The benchmarks (armkit::bench) as functions: settings and results (picklable, for the Dask
// scale-out in armkit/bench.py), shards and their merge, the JSON of each benchmark, and IK
// solvers written in Python measured beside armkit's.

#include <pybind11/functional.h>

#include "armkit/bench/control_bench.hpp"
#include "armkit/bench/ik_bench.hpp"
#include "armkit/bench/plan_bench.hpp"
#include "armkit/bench/shard.hpp"
#include "armkit/bench/traj_bench.hpp"
#ifdef ARMKIT_PYTHON_HIL
#include "armkit/bench/link_bench.hpp"
#endif
#include "common.hpp"
#include "ik_solver.hpp"

namespace armkit::python {

using namespace armkit::bench;  // NOLINT: the bindings name every benchmark type

std::shared_ptr<py::object> share_python_object(py::object o) {
  return std::shared_ptr<py::object>(new py::object(std::move(o)), [](py::object* p) {
    py::gil_scoped_acquire gil;
    delete p;
  });
}

namespace {

class PythonIkSolver : public IkSolver {
 public:
  PythonIkSolver(KinematicChainPtr chain, std::string name, std::shared_ptr<py::object> fn)
      : IkSolver(std::move(chain)), name_(std::move(name)), fn_(std::move(fn)) {}
  [[nodiscard]] std::string name() const override { return name_; }

 protected:
  IkResult do_solve(const Pose& X_WT, const VecX& seed, const IkSettings& settings) override {
    (void)settings;
    IkResult r;
    r.attempts = 1;
    py::gil_scoped_acquire gil;
    const py::object answer = (*fn_)(pose_to_array(X_WT), seed);
    if (answer.is_none()) return r;
    r.q = answer.cast<VecX>();
    r.status = r.q.size() == chain_->dof() && r.q.allFinite() ? IkStatus::kSolved
                                                              : IkStatus::kNoSolutionInBudget;
    if (!r.solved()) r.q.resize(0);
    return r;
  }

 private:
  std::string name_;
  std::shared_ptr<py::object> fn_;
};

using PySolvers = std::vector<std::pair<std::string, py::object>>;

IkBenchSettings with_solvers(IkBenchSettings s, const PySolvers& solvers) {
  for (const auto& [name, fn] : solvers) {
    auto shared = share_python_object(fn);
    s.extra_solvers.push_back({name, [name = name, shared](KinematicChainPtr chain) {
                                 return make_python_ik_solver(std::move(chain), name, shared);
                               }});
  }
  return s;
}

py::object json_loads(const std::string& text) {
  return py::module_::import("json").attr("loads")(text);
}

// Pickled state of the settings and results: tuples of their fields.

py::tuple ik_settings_state(const IkBenchSettings& s) {
  return py::make_tuple(s.urdf, s.base, s.tip, s.samples, s.budget_ms, s.seed_mode, s.solvers,
                        s.samples_in, s.samples_out, s.seed, s.tolerance, s.rot_tolerance,
                        s.threads, s.budget_sweep, s.all_branches, s.quiet, s.csv_format);
}

IkBenchSettings ik_settings_from(const py::tuple& t) {
  IkBenchSettings s;
  size_t i = 0;
  s.urdf = t[i++].cast<std::string>();
  s.base = t[i++].cast<std::string>();
  s.tip = t[i++].cast<std::string>();
  s.samples = t[i++].cast<int>();
  s.budget_ms = t[i++].cast<double>();
  s.seed_mode = t[i++].cast<std::string>();
  s.solvers = t[i++].cast<std::vector<std::string>>();
  s.samples_in = t[i++].cast<std::string>();
  s.samples_out = t[i++].cast<std::string>();
  s.seed = t[i++].cast<std::uint64_t>();
  s.tolerance = t[i++].cast<double>();
  s.rot_tolerance = t[i++].cast<double>();
  s.threads = t[i++].cast<int>();
  s.budget_sweep = t[i++].cast<bool>();
  s.all_branches = t[i++].cast<bool>();
  s.quiet = t[i++].cast<bool>();
  s.csv_format = t[i++].cast<std::string>();
  return s;
}

py::tuple ik_result_state(const IkBenchResult& r) {
  py::list rows;
  for (const auto& w : r.rows) {
    py::list q;
    for (const auto& k : w.queries)
      q.append(py::make_tuple(k.found, k.solve_us, k.position_error, k.orientation_error,
                              k.joints_error));
    rows.append(py::make_tuple(w.solver, w.solved, w.wrong, w.n, w.ms, w.joint_jump_sum,
                               w.deterministic, w.attempts, w.iterations, q));
  }
  py::list sweep, threads;
  for (const auto& b : r.budget_sweep) sweep.append(py::make_tuple(b.budget_ms, b.solve_rate));
  for (const auto& t : r.thread_scaling)
    threads.append(py::make_tuple(t.threads, t.queries_per_s, t.solve_rate));
  py::object branches = py::none();
  if (r.all_branches)
    branches = py::make_tuple(r.all_branches->truth_found, r.all_branches->mean_solutions,
                              r.all_branches->mean_us);
  return py::make_tuple(r.robot, r.file, r.base, r.tip, r.dof, r.samples, r.rotation_tolerance,
                        r.analytic_applies, rows, r.skipped, sweep, branches, threads);
}

IkBenchResult ik_result_from(const py::tuple& t) {
  IkBenchResult r;
  r.robot = t[0].cast<std::string>();
  r.file = t[1].cast<std::string>();
  r.base = t[2].cast<std::string>();
  r.tip = t[3].cast<std::string>();
  r.dof = t[4].cast<int>();
  r.samples = t[5].cast<size_t>();
  r.rotation_tolerance = t[6].cast<double>();
  r.analytic_applies = t[7].cast<bool>();
  for (const auto& h : t[8].cast<py::list>()) {
    const auto w = h.cast<py::tuple>();
    IkSolverRow row;
    row.solver = w[0].cast<std::string>();
    row.solved = w[1].cast<int>();
    row.wrong = w[2].cast<int>();
    row.n = w[3].cast<int>();
    row.ms = w[4].cast<std::vector<double>>();
    row.joint_jump_sum = w[5].cast<double>();
    row.deterministic = w[6].cast<bool>();
    row.attempts = w[7].cast<double>();
    row.iterations = w[8].cast<double>();
    for (const auto& qh : w[9].cast<py::list>()) {
      const auto q = qh.cast<py::tuple>();
      row.queries.push_back({q[0].cast<bool>(), q[1].cast<double>(), q[2].cast<double>(),
                             q[3].cast<double>(), q[4].cast<double>()});
    }
    r.rows.push_back(std::move(row));
  }
  r.skipped = t[9].cast<std::vector<std::string>>();
  for (const auto& h : t[10].cast<py::list>()) {
    const auto b = h.cast<py::tuple>();
    r.budget_sweep.push_back({b[0].cast<double>(), b[1].cast<double>()});
  }
  if (!t[11].is_none()) {
    const auto b = t[11].cast<py::tuple>();
    r.all_branches = IkAllBranches{b[0].cast<double>(), b[1].cast<double>(), b[2].cast<double>()};
  }
  for (const auto& h : t[12].cast<py::list>()) {
    const auto b = h.cast<py::tuple>();
    r.thread_scaling.push_back({b[0].cast<int>(), b[1].cast<double>(), b[2].cast<double>()});
  }
  return r;
}

py::tuple plan_settings_state(const PlanBenchSettings& s) {
  return py::make_tuple(s.robot, s.srdf, s.problems, s.seeds, s.time_limit, s.resolution,
                        s.planners, s.max_per_dir, s.no_peer, s.fcl_peer, s.quiet);
}

PlanBenchSettings plan_settings_from(const py::tuple& t) {
  PlanBenchSettings s;
  s.robot = t[0].cast<std::string>();
  s.srdf = t[1].cast<std::string>();
  s.problems = t[2].cast<std::vector<std::string>>();
  s.seeds = t[3].cast<int>();
  s.time_limit = t[4].cast<double>();
  s.resolution = t[5].cast<double>();
  s.planners = t[6].cast<std::string>();
  s.max_per_dir = t[7].cast<int>();
  s.no_peer = t[8].cast<bool>();
  s.fcl_peer = t[9].cast<bool>();
  s.quiet = t[10].cast<bool>();
  return s;
}

py::tuple run_state(const PlanRun& r) {
  return py::make_tuple(r.problem, r.seed, static_cast<int>(r.status), r.recheck_ok, r.time_s,
                        r.solve_s, r.simplify_s, r.verify_s, r.length, r.checks, r.exact_tests,
                        r.waypoints);
}

PlanRun run_from(const py::tuple& t) {
  PlanRun r;
  r.problem = t[0].cast<std::string>();
  r.seed = t[1].cast<std::uint64_t>();
  r.status = static_cast<PlanStatus>(t[2].cast<int>());
  r.recheck_ok = t[3].cast<bool>();
  r.time_s = t[4].cast<double>();
  r.solve_s = t[5].cast<double>();
  r.simplify_s = t[6].cast<double>();
  r.verify_s = t[7].cast<double>();
  r.length = t[8].cast<double>();
  r.checks = t[9].cast<std::uint64_t>();
  r.exact_tests = t[10].cast<std::uint64_t>();
  r.waypoints = t[11].cast<size_t>();
  return r;
}

py::tuple plan_result_state(const PlanBenchResult& r) {
  py::list invalid, planners;
  for (const auto& b : r.invalid)
    invalid.append(py::make_tuple(b.problem, b.which, b.reason, b.pairs));
  for (const auto& p : r.planners) {
    py::list runs;
    for (const auto& run : p.runs) runs.append(run_state(run));
    planners.append(py::make_tuple(p.name, runs));
  }
  return py::make_tuple(r.robot, r.problems, r.valid, invalid, r.family_valid, planners, r.wall_s);
}

PlanBenchResult plan_result_from(const py::tuple& t) {
  PlanBenchResult r;
  r.robot = t[0].cast<std::string>();
  r.problems = t[1].cast<size_t>();
  r.valid = t[2].cast<int>();
  for (const auto& h : t[3].cast<py::list>()) {
    const auto b = h.cast<py::tuple>();
    r.invalid.push_back({b[0].cast<std::string>(), b[1].cast<std::string>(),
                         b[2].cast<std::string>(),
                         b[3].cast<std::vector<std::pair<std::string, std::string>>>()});
  }
  r.family_valid = t[4].cast<std::map<std::string, int>>();
  for (const auto& h : t[5].cast<py::list>()) {
    const auto p = h.cast<py::tuple>();
    PlannerRuns runs{p[0].cast<std::string>(), {}};
    for (const auto& rh : p[1].cast<py::list>())
      runs.runs.push_back(run_from(rh.cast<py::tuple>()));
    r.planners.push_back(std::move(runs));
  }
  r.wall_s = t[6].cast<double>();
  return r;
}

template <typename T, typename Get, typename Set>
auto pickled(Get get, Set set) {
  return py::pickle([get](const T& v) { return get(v); },
                    [set](const py::tuple& t) { return set(t); });
}

void bind_ik_bench(py::module_& m) {
  py::class_<IkBenchSettings>(m, "IkBenchSettings", "What ik-bench runs (protocol A).")
      .def(py::init<>())
      .def_readwrite("urdf", &IkBenchSettings::urdf)
      .def_readwrite("base", &IkBenchSettings::base)
      .def_readwrite("tip", &IkBenchSettings::tip)
      .def_readwrite("samples", &IkBenchSettings::samples)
      .def_readwrite("budget_ms", &IkBenchSettings::budget_ms)
      .def_readwrite("seed_mode", &IkBenchSettings::seed_mode)
      .def_readwrite("solvers", &IkBenchSettings::solvers)
      .def_readwrite("samples_in", &IkBenchSettings::samples_in)
      .def_readwrite("samples_out", &IkBenchSettings::samples_out)
      .def_readwrite("seed", &IkBenchSettings::seed)
      .def_readwrite("tolerance", &IkBenchSettings::tolerance)
      .def_readwrite("rot_tolerance", &IkBenchSettings::rot_tolerance)
      .def_readwrite("threads", &IkBenchSettings::threads)
      .def_readwrite("budget_sweep", &IkBenchSettings::budget_sweep)
      .def_readwrite("all_branches", &IkBenchSettings::all_branches)
      .def_readwrite("quiet", &IkBenchSettings::quiet)
      .def_readwrite("csv_format", &IkBenchSettings::csv_format)
      .def(pickled<IkBenchSettings>(ik_settings_state, ik_settings_from));
  py::class_<IkBenchResult>(m, "IkBenchResult",
                            "What ik-bench measured (see ik_json for the dict).")
      .def_readonly("samples", &IkBenchResult::samples)
      .def_property_readonly("solvers",
                             [](const IkBenchResult& r) {
                               std::vector<std::string> out;
                               for (const auto& row : r.rows) out.push_back(row.solver);
                               return out;
                             })
      .def_property_readonly(
          "solved",
          [](const IkBenchResult& r) {
            std::map<std::string, int> out;
            for (const auto& row : r.rows) out[row.solver] = row.solved;
            return out;
          },
          "Checked successes per solver.")
      .def(pickled<IkBenchResult>(ik_result_state, ik_result_from));

  m.def(
      "run_ik",
      [](const IkBenchSettings& s, const PySolvers& solvers) {
        const IkBenchSettings all = with_solvers(s, solvers);
        py::gil_scoped_release release;
        return run_ik_bench(all);
      },
      py::arg("settings"), py::arg("solvers") = PySolvers{},
      "run_ik_bench with Python solvers [(name, fn(target (4, 4), seed (dof,)) -> q or None)].");
  m.def(
      "run_ik_range",
      [](const IkBenchSettings& s, size_t first, size_t count, const PySolvers& solvers) {
        const IkBenchSettings all = with_solvers(s, solvers);
        py::gil_scoped_release release;
        return run_ik_bench_range(all, first, count);
      },
      py::arg("settings"), py::arg("first"), py::arg("count"), py::arg("solvers") = PySolvers{},
      "The shard of queries [first, first + count) of the run.");
  m.def("merge_ik", &merge_ik_bench, py::arg("shards"), "The shards of one run, merged in order.");
  m.def("ik_json", &ik_bench_json, py::arg("settings"), py::arg("result"), "ik-bench's JSON text.");
  m.def("ik_csv", &ik_bench_csv, py::arg("settings"), py::arg("result"));
}

void bind_plan_bench(py::module_& m) {
  py::class_<PlanBenchSettings>(m, "PlanBenchSettings", "What plan-bench runs.")
      .def(py::init<>())
      .def_readwrite("robot", &PlanBenchSettings::robot)
      .def_readwrite("srdf", &PlanBenchSettings::srdf)
      .def_readwrite("problems", &PlanBenchSettings::problems)
      .def_readwrite("seeds", &PlanBenchSettings::seeds)
      .def_readwrite("time_limit", &PlanBenchSettings::time_limit)
      .def_readwrite("resolution", &PlanBenchSettings::resolution)
      .def_readwrite("planners", &PlanBenchSettings::planners)
      .def_readwrite("max_per_dir", &PlanBenchSettings::max_per_dir)
      .def_readwrite("no_peer", &PlanBenchSettings::no_peer)
      .def_readwrite("fcl_peer", &PlanBenchSettings::fcl_peer)
      .def_readwrite("quiet", &PlanBenchSettings::quiet)
      .def(pickled<PlanBenchSettings>(plan_settings_state, plan_settings_from));
  py::class_<PlanBenchResult>(m, "PlanBenchResult", "What plan-bench measured (see plan_json).")
      .def_readonly("problems", &PlanBenchResult::problems)
      .def_readonly("valid", &PlanBenchResult::valid)
      .def_readwrite("wall_s", &PlanBenchResult::wall_s)
      .def_property_readonly(
          "runs",
          [](const PlanBenchResult& r) {
            py::dict out;
            for (const auto& p : r.planners) {
              py::list runs;
              for (const auto& run : p.runs) runs.append(run_state(run));
              out[py::str(p.name)] = runs;
            }
            return out;
          },
          "Per planner, every run as (problem, seed, status, recheck_ok, time_s, "
          "solve_s, simplify_s, verify_s, length, checks, exact_tests, waypoints).")
      .def(pickled<PlanBenchResult>(plan_result_state, plan_result_from));
  py::class_<MoveItRobot>(m, "PlanningRobot", "A robot loaded for the planning benchmarks.");
  m.def("load_planning_robot", &load_planning_robot, py::arg("urdf"), py::arg("srdf") = "",
        py::call_guard<py::gil_scoped_release>());
  py::class_<MoveItProblemFiles>(m, "ProblemFiles",
                                 "A MotionBenchMaker problem's scene and request.")
      .def_readonly("family", &MoveItProblemFiles::family)
      .def_readonly("name", &MoveItProblemFiles::name)
      .def_readonly("scene", &MoveItProblemFiles::scene)
      .def_readonly("request", &MoveItProblemFiles::request)
      .def(pickled<MoveItProblemFiles>(
          [](const MoveItProblemFiles& p) {
            return py::make_tuple(p.family, p.name, p.scene, p.request);
          },
          [](const py::tuple& t) {
            return MoveItProblemFiles{t[0].cast<std::string>(), t[1].cast<std::string>(),
                                      t[2].cast<std::filesystem::path>(),
                                      t[3].cast<std::filesystem::path>()};
          }));
  m.def("find_problems", &find_moveit_problems, py::arg("dirs"), py::arg("max_per_dir") = 0,
        "The problems of MotionBenchMaker folders, in plan-bench's order.");
  m.def("run_plan", &run_plan_bench, py::arg("settings"), py::call_guard<py::gil_scoped_release>());
  m.def("run_plan_problems", &run_plan_bench_problems, py::arg("settings"), py::arg("robot"),
        py::arg("problems"), py::call_guard<py::gil_scoped_release>(),
        "plan-bench on some of the problems, with a loaded robot (a shard).");
  m.def("merge_plan", &merge_plan_bench, py::arg("shards"),
        "The shards of one run, merged in order.");
  m.def("plan_json", &plan_bench_json, py::arg("settings"), py::arg("result"),
        "plan-bench's JSON text.");
  m.def("plan_ompl_log", &plan_bench_ompl_log, py::arg("settings"), py::arg("result"));
}

void bind_other_benches(py::module_& m) {
  m.def(
      "collision",
      [](const std::string& robot, const std::vector<std::string>& problems,
         const std::string& srdf, int samples, int max_per_dir) {
        CollisionBenchSettings s;
        s.robot = robot;
        s.srdf = srdf;
        s.problems = problems;
        s.samples = samples;
        s.max_per_dir = max_per_dir;
        std::string json;
        {
          py::gil_scoped_release release;
          json = collision_bench_json(run_collision_bench(s));
        }
        return json_loads(json);
      },
      py::arg("robot"), py::arg("problems"), py::arg("srdf") = "", py::arg("samples") = 20000,
      py::arg("max_per_dir") = 10,
      "collision-bench: validity checks per second; its JSON as a dict.");
  m.def(
      "traj",
      [](const std::vector<std::string>& paths, bool smoke, int grid_points, int repeats,
         bool per_path) {
        TrajBenchSettings s;
        s.paths = paths;
        s.smoke = smoke;
        s.grid_points = grid_points;
        s.repeats = repeats;
        s.per_path = per_path;
        std::string json;
        {
          py::gil_scoped_release release;
          json = traj_bench_json(s, run_traj_bench(s));
        }
        return json_loads(json);
      },
      py::arg("paths") = std::vector<std::string>{"builtin"}, py::arg("smoke") = false,
      py::arg("grid_points") = 2001, py::arg("repeats") = 3, py::arg("per_path") = false,
      "traj-bench: every time parameterisation against the time-optimal reference; its JSON.");
  m.def(
      "control",
      [](double payload, int trials, bool quick) {
        ControlBenchSettings s;
        s.payload = payload;
        s.trials = trials;
        s.quick = quick;
        std::string json;
        {
          py::gil_scoped_release release;
          check_control_bench_settings(s);
          json = control_bench_json(s, run_control_bench(s));
        }
        return json_loads(json);
      },
      py::arg("payload") = 0.85, py::arg("trials") = 20, py::arg("quick") = false,
      "control-bench on the simulated mega6; its JSON as a dict.");
#ifdef ARMKIT_PYTHON_HIL
  m.def(
      "link",
      [](bool hil, const std::filesystem::path& elf, const std::string& port, int baud, long frames,
         double corrupt, bool quick) {
        LinkBenchSettings s;
        s.hil = hil;
        s.elf = elf;
        s.port = port;
        s.baud = baud;
        s.frames = frames;
        s.corrupt = corrupt;
        s.quick = quick;
        std::string json;
        {
          py::gil_scoped_release release;
          check_link_bench_settings(s);
          json = link_bench_json(s, run_link_bench(s));
        }
        return json_loads(json);
      },
      py::arg("hil") = true, py::arg("elf") = "", py::arg("port") = "", py::arg("baud") = 1000000,
      py::arg("frames") = 100000, py::arg("corrupt") = 0.01, py::arg("quick") = false,
      "link-bench (the firmware in the emulator, or a port); its JSON as a dict.");
#endif
}

}  // namespace

std::unique_ptr<IkSolver> make_python_ik_solver(KinematicChainPtr chain, std::string name,
                                                std::shared_ptr<py::object> fn) {
  return std::make_unique<PythonIkSolver>(std::move(chain), std::move(name), std::move(fn));
}

void bind_bench(py::module_& m) {
  bind_ik_bench(m);
  bind_plan_bench(m);
  bind_other_benches(m);
}

}  // namespace armkit::python
