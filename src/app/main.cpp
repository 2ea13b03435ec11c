// armkit command-line entry point. Exit codes: 0 ok, 1 the job failed, 2 bad input.

#include <CLI/CLI.hpp>
#include <functional>
#include <iostream>

#include "armkit/core/error.hpp"
#include "armkit/core/version.hpp"
#include "control_cli.hpp"
#include "firmware_cli.hpp"
#include "ik_cli.hpp"
#include "plan_cli.hpp"
#include "robot_cli.hpp"
#include "soak_cli.hpp"
#include "task_cli.hpp"
#ifdef ARMKIT_WITH_HIL
#include "link_cli.hpp"
#endif
#include "traj_cli.hpp"
#include "view_cli.hpp"

int main(int argc, char** argv) {
  CLI::App app{"armkit: motion planning and trajectory optimisation for robot arms"};
  app.set_version_flag("--version", std::string("armkit ") + std::string(armkit::version()));
  app.require_subcommand(1);
  std::function<int()> run;
  armkit::cli::add_robot_commands(app, run);
  armkit::cli::add_ik_commands(app, run);
  armkit::cli::add_trajectory_commands(app, run);
  armkit::cli::add_planning_commands(app, run);
  armkit::cli::add_task_commands(app, run);
  armkit::cli::add_control_commands(app, run);
  armkit::cli::add_soak_command(app, run);
  armkit::cli::add_firmware_commands(app, run);
  armkit::cli::add_view_command(app, run);
#ifdef ARMKIT_WITH_HIL
  armkit::cli::add_link_commands(app, run);
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? armkit::cli::kOk : armkit::cli::kBadInput;
  }
  try {
    return run ? run() : armkit::cli::kBadInput;
  } catch (const armkit::Error& e) {
    std::cerr << "armkit: error: " << e.what() << "\n";
    return armkit::cli::kBadInput;
  } catch (const std::exception& e) {
    std::cerr << "armkit: failed: " << e.what() << "\n";
    return armkit::cli::kJobFailed;
  }
}
