// Benchmarks your own IK solver (damped least squares) under protocol A: random reachable poses, a
// budget per query, every answer checked by an independent FK, beside armkit's and KDL's solvers.
#include <armkit/armkit.hpp>
#include <armkit/bench/ik_bench.hpp>

class DlsSolver : public armkit::IkSolver {
 public:
  using IkSolver::IkSolver;
  std::string name() const override { return "mine"; }

 protected:
  armkit::IkResult do_solve(const armkit::Pose& X_WT, const armkit::VecX& seed,
                            const armkit::IkSettings& settings) override {
    armkit::IkResult r;  // IkSolver::solve checks the answer and times the call
    r.attempts = 1;
    for (r.q = seed; r.iterations < std::min(settings.max_iterations, 300); ++r.iterations) {
      armkit::jacobian(*chain_, ws_, r.q);  // FK first: ws_.X_WT is the tool pose at r.q
      r.error = armkit::pose_error(X_WT, ws_.X_WT);
      if (armkit::within_tolerance(r.error, settings.tolerance)) {
        r.status = armkit::IkStatus::kSolved;
        return r;
      }
      const Eigen::Matrix<double, 6, 6> JJt = ws_.J * ws_.J.transpose();
      r.q += ws_.J.transpose() * (JJt + 1e-4 * JJt.Identity()).ldlt().solve(r.error);  // λ² = 1e-4
      r.q = r.q.cwiseMax(chain_->lower()).cwiseMin(chain_->upper());
    }
    return r;
  }
};

int main() {
  armkit::bench::IkBenchSettings settings;
  settings.urdf = "mega6";
  settings.samples = 200;  // protocol A's 10 000 take longer; `solvers` empty: all that apply
  settings.quiet = true;   // no progress bar
  settings.extra_solvers.push_back({"mine", [](auto c) { return std::make_unique<DlsSolver>(c); }});
  const armkit::bench::IkBenchResult result = armkit::bench::run_ik_bench(settings);
  armkit::bench::print_ik_bench_table(settings, result);
  return result.rows.back().solved > 0 ? 0 : 1;
}
