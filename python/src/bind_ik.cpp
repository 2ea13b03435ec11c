// Inverse kinematics: every solver and mode, single and batched over (N, 4, 4) or (N, 7) poses on
// several threads; velocity IK.

#include <algorithm>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>

#include "armkit/ik/ik.hpp"
#include "common.hpp"
#include "ik_solver.hpp"

namespace armkit::python {
namespace {

py::dict result_dict(const IkResult& r) {
  py::dict d;
  d["status"] = r.status;
  d["solved"] = r.solved();
  d["q"] = r.q;
  d["solutions"] = r.solutions;
  d["error"] = r.error;
  d["iterations"] = r.iterations;
  d["attempts"] = r.attempts;
  d["elapsed_s"] = r.elapsed_s;
  return d;
}

/// Where a batch writes its answers: the numpy buffers (allocated under the GIL, written without
/// it) and, for the modes that collect them, every solution.
struct BatchOut {
  int dof = 0;
  double* q = nullptr;
  bool* solved = nullptr;
  int* status = nullptr;
  int* iterations = nullptr;
  double* elapsed = nullptr;
  double* error = nullptr;
  std::vector<std::vector<VecX>>* solutions = nullptr;
};

/// Solves poses[i] from seeds[i] (or the one seed) for i in [begin, end) with `solver`.
void solve_range(IkSolver& solver, const std::vector<Pose>& poses, const std::vector<VecX>& seeds,
                 const IkSettings& settings, size_t begin, size_t end, const BatchOut& out) {
  const auto dof = static_cast<size_t>(out.dof);
  for (size_t i = begin; i < end; ++i) {
    IkResult r = solver.solve(poses[i], seeds.size() == 1 ? seeds[0] : seeds[i], settings);
    for (size_t j = 0; j < dof; ++j)
      out.q[i * dof + j] =
          r.solved() ? r.q[static_cast<Eigen::Index>(j)] : std::numeric_limits<double>::quiet_NaN();
    out.solved[i] = r.solved();
    out.status[i] = static_cast<int>(r.status);
    out.iterations[i] = r.iterations;
    out.elapsed[i] = r.elapsed_s;
    for (int k = 0; k < 6; ++k) out.error[i * 6 + static_cast<size_t>(k)] = r.error[k];
    if (out.solutions) (*out.solutions)[i] = std::move(r.solutions);
  }
}

}  // namespace

void bind_ik(py::module_& m) {
  py::enum_<IkStatus>(m, "IkStatus")
      .value("SOLVED", IkStatus::kSolved)
      .value("NO_SOLUTION_IN_BUDGET", IkStatus::kNoSolutionInBudget)
      .value("UNREACHABLE", IkStatus::kUnreachable);
  py::enum_<IkMode>(m, "IkMode")
      .value("FIRST", IkMode::kFirst, "stop at the first solution")
      .value("CLOSEST_TO_SEED", IkMode::kClosestToSeed, "use the budget, keep the closest")
      .value("ALL", IkMode::kAll, "use the budget, return every distinct solution");

  py::class_<IkSettings>(m, "IkSettings", "Input of an IK call (budget, mode, tolerances, seed).")
      .def(py::init([](double budget_s, int max_iterations, IkMode mode, py::object tolerance,
                       std::uint64_t seed, double distinct, int max_solutions) {
             IkSettings s;
             s.budget_s = budget_s;
             s.max_iterations = max_iterations;
             s.mode = mode;
             if (!tolerance.is_none()) {
               if (py::isinstance<py::float_>(tolerance) || py::isinstance<py::int_>(tolerance))
                 s.tolerance = Vec6::Constant(tolerance.cast<double>());
               else
                 s.tolerance = tolerance.cast<Vec6>();
             }
             s.seed = seed;
             s.distinct = distinct;
             s.max_solutions = max_solutions;
             return s;
           }),
           py::arg("budget_s") = 0.005, py::arg("max_iterations") = 1 << 30,
           py::arg("mode") = IkMode::kFirst, py::arg("tolerance") = py::none(), py::arg("seed") = 1,
           py::arg("distinct") = 1e-4, py::arg("max_solutions") = 64)
      .def_readwrite("budget_s", &IkSettings::budget_s, "wall-clock budget per call (s)")
      .def_readwrite("max_iterations", &IkSettings::max_iterations)
      .def_readwrite("mode", &IkSettings::mode)
      .def_readwrite("tolerance", &IkSettings::tolerance, "(6,) m, m, m, rad, rad, rad")
      .def_readwrite("seed", &IkSettings::seed, "RNG seed of the restarts")
      .def_readwrite("distinct", &IkSettings::distinct)
      .def_readwrite("max_solutions", &IkSettings::max_solutions)
      .def_static("position_only", &IkSettings::position_only, py::arg("tol_m") = 1e-5,
                  "A (6,) tolerance freeing the rotation.");

  m.def("ik_solver_names", &ik_solver_names, "Names accepted by IkSolver.");
  m.def(
      "analytic_ik_applies",
      [](const Chain& c) {
        std::string why;
        const bool ok = analytic_ik_applies(*c.chain, &why);
        return py::make_tuple(ok, why);
      },
      py::arg("chain"), "(applies, why_not) for the analytic solver on a chain.");
  m.def(
      "pose_error",
      [](const Array& target, const Array& pose) {
        return pose_error(pose_from_array(target), pose_from_array(pose));
      },
      py::arg("target"), py::arg("pose"),
      "[p_target - p ; log(R_target R^T)] (m, rad) in the base frame.");

  py::class_<PyIkSolver>(m, "IkSolver",
                         "An IK solver on a chain, by name (see ik_solver_names()). solve and "
                         "solve_batch release the GIL; batches run on `threads` threads, one "
                         "solver each.")
      .def(py::init([](const Chain& c, const std::string& name) {
             return std::make_unique<PyIkSolver>(c.chain, name);
           }),
           py::arg("chain"), py::arg("name") = "armkit")
      .def_property_readonly("name", [](const PyIkSolver& s) { return s.name; })
      .def(
          "solve",
          [](PyIkSolver& s, const Array& pose, std::optional<VecX> seed,
             const IkSettings& settings) {
            const Pose X = pose_from_array(pose);
            const VecX q0 = seed ? *seed : s.chain->neutral();
            IkResult r;
            {
              py::gil_scoped_release release;
              std::lock_guard lock(s.mutex);
              r = s.solver->solve(X, q0, settings);
            }
            return result_dict(r);
          },
          py::arg("pose"), py::arg("seed") = py::none(), py::arg("settings") = IkSettings{},
          "Solves for a (4, 4) or (7,) tool pose from `seed` (default: the middle of the limits). "
          "Returns a dict: status, solved, q, solutions, error, iterations, attempts, elapsed_s.")
      .def(
          "solve_batch",
          [](PyIkSolver& s, const Array& poses, std::optional<Array> seeds,
             const IkSettings& settings, int threads) {
            const std::vector<Pose> X = poses_from_array(poses);
            const int dof = s.chain->dof();
            std::vector<VecX> q0 = seeds ? configurations(*seeds, "solve_batch seeds")
                                         : std::vector<VecX>{s.chain->neutral()};
            if (q0.size() != 1 && q0.size() != X.size())
              throw InvalidArgument("solve_batch: " + std::to_string(q0.size()) + " seeds for " +
                                    std::to_string(X.size()) + " poses");
            if (threads < 1) throw InvalidArgument("solve_batch: threads must be >= 1");
            const auto n = static_cast<py::ssize_t>(X.size());
            Array q({n, py::ssize_t{dof}});
            py::array_t<bool> solved(n);
            py::array_t<int> status(n), iterations(n);
            Array elapsed(n), error({n, py::ssize_t{6}});
            std::vector<std::vector<VecX>> solutions(settings.mode == IkMode::kFirst ? 0
                                                                                     : X.size());
            const BatchOut out{dof,
                               q.mutable_data(),
                               solved.mutable_data(),
                               status.mutable_data(),
                               iterations.mutable_data(),
                               elapsed.mutable_data(),
                               error.mutable_data(),
                               settings.mode == IkMode::kFirst ? nullptr : &solutions};
            {
              py::gil_scoped_release release;
              const size_t T =
                  std::min<size_t>(static_cast<size_t>(threads), std::max<size_t>(X.size(), 1));
              if (T <= 1) {
                std::lock_guard lock(s.mutex);
                solve_range(*s.solver, X, q0, settings, 0, X.size(), out);
              } else {
                std::vector<std::thread> pool;
                std::vector<std::exception_ptr> errors(T);
                std::vector<std::unique_ptr<IkSolver>> solvers;
                for (size_t t = 0; t < T; ++t) solvers.push_back(make_ik_solver(s.name, s.chain));
                const size_t chunk = (X.size() + T - 1) / T;
                for (size_t t = 0; t < T; ++t)
                  pool.emplace_back([&, t] {
                    try {
                      solve_range(*solvers[t], X, q0, settings, t * chunk,
                                  std::min(X.size(), (t + 1) * chunk), out);
                    } catch (...) {
                      errors[t] = std::current_exception();
                    }
                  });
                for (auto& th : pool) th.join();
                for (auto& e : errors)
                  if (e) std::rethrow_exception(e);
              }
            }
            py::dict d;
            d["q"] = q;
            d["solved"] = solved;
            d["status"] = status;
            d["iterations"] = iterations;
            d["elapsed_s"] = elapsed;
            d["error"] = error;
            if (settings.mode != IkMode::kFirst) {
              py::list sols;
              for (const auto& found : solutions) sols.append(configurations_to_array(found, dof));
              d["solutions"] = sols;
            }
            return d;
          },
          py::arg("poses"), py::arg("seeds") = py::none(), py::arg("settings") = IkSettings{},
          py::arg("threads") = 1,
          "Solves (N, 4, 4) or (N, 7) poses from seeds (N, dof) or one (dof,) seed (default the "
          "middle of the limits) on `threads` threads. Returns a dict of arrays: q (N, dof), NaN "
          "where unsolved; solved (N,); status (N,) (IkStatus values); iterations; elapsed_s; "
          "error (N, 6); and for the modes CLOSEST_TO_SEED and ALL `solutions`, a list of "
          "(k, dof) arrays.");

  m.def(
      "velocity_ik",
      [](const Chain& c, const VecX& q, const Vec6& twist, double threshold, double max_damping) {
        const VelocityIkResult r = velocity_ik(*c.chain, *c.ws, q, twist, threshold, max_damping);
        py::dict d;
        d["qdot"] = r.qdot;
        d["manipulability"] = r.manipulability;
        d["damping"] = r.damping;
        return d;
      },
      py::arg("chain"), py::arg("q"), py::arg("twist"), py::arg("threshold") = 1e-3,
      py::arg("max_damping") = 0.05,
      "Joint velocities for a tool twist [v; w] (m/s, rad/s) by damped least squares.");
}

}  // namespace armkit::python
