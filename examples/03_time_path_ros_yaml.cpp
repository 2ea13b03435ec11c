// Times a path without a planner, within the model's velocity and acceleration limits (scaled),
// and writes it as a ROS trajectory_msgs/JointTrajectory (YAML) to the file named on the command
// line.
#include <cstdio>
#include <fstream>

#include <armkit/armkit.hpp>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT.yaml\n", argv[0]);
    return 2;
  }
  const armkit::RobotModelPtr model = armkit::load_robot("mega6");
  const armkit::KinematicChainPtr chain = armkit::KinematicChain::extract_default(model);
  const auto group =
      armkit::PlanningGroup::from_chain(*model, chain->base_link(), chain->tip_link());

  // Four waypoints: every joint from the middle of its range towards its upper limit, towards the
  // lower one and back; in chain variables, mapped to full model configurations.
  const armkit::VecX mid = chain->neutral(), zero = armkit::VecX::Zero(model->num_positions());
  std::vector<armkit::VecX> path;
  for (const double s : {0.0, 0.6, -0.3, 0.0})
    path.push_back(chain->to_model(mid + s * (chain->upper() - mid), zero));

  armkit::TimedPathSettings settings;
  settings.timing = {.velocity_scaling = 0.5, .acceleration_scaling = 0.5};
  const armkit::TimingResult timed =
      armkit::time_path(group, path, armkit::group_limits(*model, group), settings);
  std::printf("%zu waypoints timed: %d knots, %.3f s\n", path.size(), timed.trajectory.num_knots(),
              timed.trajectory.duration());
  if (!timed.ok()) return 1;

  std::ofstream out(argv[1]);
  out << armkit::to_joint_trajectory_yaml(timed.trajectory);
  std::printf("wrote %s\n", argv[1]);
  return out ? 0 : 1;
}
