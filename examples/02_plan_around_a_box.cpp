// Plans around a box: the robot's collision model, a scene of the caller's with a box in it and a
// planner. The straight joint-space line from start to goal runs through the box.
#include <cstdio>
#include <iostream>

#include <armkit/armkit.hpp>

int main() {
  const armkit::RobotModelPtr model = armkit::load_robot("mega6");
  const armkit::KinematicChainPtr chain = armkit::KinematicChain::extract_default(model);
  // The collision model is immutable and shared; every scene over it is its caller's own.
  auto collision = std::make_shared<armkit::CollisionModel>(model, armkit::compute_acm(model));
  armkit::CollisionScene scene(collision);

  // Start and goal in chain variables (rad); the planner takes full model configurations.
  const armkit::VecX a = (armkit::VecX(6) << 1.0, 0.0, -0.3, 0.0, 0.5, 0.0).finished();
  const armkit::VecX b = (armkit::VecX(6) << -1.0, 0.0, -0.3, 0.0, 0.5, 0.0).finished();
  const armkit::VecX zero = armkit::VecX::Zero(model->num_positions());
  const armkit::VecX start = chain->to_model(a, zero), goal = chain->to_model(b, zero);

  // A 10 cm cube where the tool is halfway along the straight line (chain base frame = world).
  armkit::ChainWorkspace ws(*chain);
  const armkit::Pose X_box(
      Eigen::Translation3d(armkit::tcp_pose(*chain, ws, (a + b) / 2).translation()));
  scene.add_object(armkit::SceneObjectDescription::single(
      "box", armkit::Geometry::box(armkit::Vec3::Constant(0.1)), X_box));

  armkit::MotionPlanner planner(
      scene, armkit::PlanningGroup::from_chain(*model, chain->base_link(), chain->tip_link()));
  armkit::PlannerSettings settings;
  settings.seed = 1;  // deterministic: the same path on every run
  const armkit::PlanResult result = planner.plan(start, {goal}, settings);
  const bool blocked = !planner.motion_valid(start, goal, 0.01);  // checked every 0.01 rad
  std::printf("%s: %zu waypoints, %.3f rad long; the straight line is %.3f rad and %s\n",
              armkit::to_string(result.status), result.path.size(), result.length, (b - a).norm(),
              blocked ? "blocked" : "free");
  for (const armkit::VecX& q : result.path)  // back in chain variables (rad)
    std::cout << "  " << chain->from_model(q).transpose() << "\n";
  return blocked && result.success() && planner.path_valid_exact(result.path, 0.01) ? 0 : 1;
}
