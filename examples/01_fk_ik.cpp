// Loads a shipped robot, computes the tool pose of a configuration (FK), solves it back (IK) and
// checks the round trip: the IK answer's tool pose must match the target within the tolerance.
#include <cstdio>

#include <armkit/armkit.hpp>

int main() {
  const armkit::RobotModelPtr model = armkit::load_robot("mega6");
  const armkit::KinematicChainPtr chain = armkit::KinematicChain::extract_default(model);
  armkit::ChainWorkspace ws(*chain);
  std::printf("%s: %d joints, %s -> %s\n", model->name().c_str(), chain->dof(),
              chain->base_link().c_str(), chain->tip_link().c_str());

  // FK: the tool pose (base frame) of a configuration a quarter of the way to the upper limits.
  const armkit::VecX q_true = chain->neutral() + 0.25 * (chain->upper() - chain->neutral());
  const armkit::Pose X_target = armkit::tcp_pose(*chain, ws, q_true);
  const armkit::Vec3 p = X_target.translation();
  std::printf("FK: tool at (%.4f, %.4f, %.4f) m\n", p.x(), p.y(), p.z());

  // IK from the neutral configuration; the answer may be another branch than q_true.
  const auto ik = armkit::make_ik_solver("armkit", chain);
  armkit::IkSettings settings;
  settings.budget_s = 0.05;
  const armkit::IkResult result = ik->solve(X_target, chain->neutral(), settings);
  std::printf("IK: %s after %d iterations, %.2f ms\n", result.solved() ? "solved" : "no solution",
              result.iterations, 1e3 * result.elapsed_s);
  if (!result.solved()) return 1;

  // Round trip: FK of the answer against the target, component by component (m, rad).
  const armkit::Vec6 e = armkit::pose_error(X_target, armkit::tcp_pose(*chain, ws, result.q));
  std::printf("round trip: %.2e m, %.2e rad\n", e.head<3>().norm(), e.tail<3>().norm());
  return armkit::within_tolerance(e, settings.tolerance) ? 0 : 1;
}
