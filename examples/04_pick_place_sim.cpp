// Plans a pick-and-place scenario (a YAML file named on the command line) and executes the plan on
// the simulated arm: MuJoCo physics, the servo model, the hybrid controller and the safety monitor.
#include <cstdio>

#include <armkit/armkit.hpp>

int main(int argc, char** argv) {
  const char* file = argc > 1 ? argv[1] : "scenarios/mega6/pick_place.yaml";
  const armkit::Plan plan = armkit::plan_scenario(armkit::load_scenario(file));
  if (!plan.success) {
    std::printf("planning failed at %s: %s\n", plan.failure->stage.c_str(),
                plan.failure->reason.c_str());
    return 1;
  }
  std::printf("%zu segments, %.2f s of motion, planned in %.2f s\n", plan.segments.size(),
              plan.motion_s, plan.planning_s);

  armkit::ExecutionRig rig = armkit::make_rig(plan);  // the simulated arm by default
  const armkit::ExecutionReport report = armkit::execute(plan, rig);
  std::printf("executed %.2f s, TCP error rms %.2f mm, max %.2f mm\n", report.duration_s,
              report.ee_rms_mm, report.ee_max_mm);
  for (const armkit::PlaceMetrics& place : report.places)
    std::printf("placed %s %.2f mm from where it was planned\n", place.object.c_str(),
                1e3 * place.error_m.norm());
  if (!report.completed) std::printf("execution stopped: %s\n", report.fault.c_str());
  return report.completed ? 0 : 1;
}
