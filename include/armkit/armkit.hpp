#pragma once
/// @file
/// Every public header of armkit, for programs that would rather write one include than find the
/// right ones. Each header also compiles alone; including only what a file uses builds faster.
/// Linking: `armkit::armkit` links every layer; a program may instead link the `armkit::<layer>`
/// targets it calls (the layer of a header is its folder). `armkit::hil` is built only where
/// simavr is found (`armkit::armkit` links it then).

#include "armkit/core/check.hpp"
#include "armkit/core/enum_names.hpp"
#include "armkit/core/error.hpp"
#include "armkit/core/paths.hpp"
#include "armkit/core/random.hpp"
#include "armkit/core/sincos.hpp"
#include "armkit/core/text.hpp"
#include "armkit/core/types.hpp"
#include "armkit/core/version.hpp"

#include "armkit/model/load.hpp"
#include "armkit/model/moveit_scene.hpp"
#include "armkit/model/robot_model.hpp"
#include "armkit/model/servo.hpp"
#include "armkit/model/srdf.hpp"

#include "armkit/kinematics/chain.hpp"
#include "armkit/kinematics/forward_kinematics.hpp"
#include "armkit/kinematics/statics.hpp"
#include "armkit/kinematics/torque_budget.hpp"

#include "armkit/ik/ik.hpp"

#include "armkit/trajectory/cubic_trajectory.hpp"
#include "armkit/trajectory/spline_timing.hpp"
#include "armkit/trajectory/time_optimal.hpp"
#include "armkit/trajectory/time_parameterization.hpp"
#include "armkit/trajectory/trajectory_io.hpp"

#include "armkit/collision/acm.hpp"
#include "armkit/collision/collision_model.hpp"
#include "armkit/collision/collision_scene.hpp"
#include "armkit/collision/fcl_baseline.hpp"

#include "armkit/plan/plan.hpp"
#include "armkit/plan/plan_io.hpp"

#include "armkit/planning/moveit_request.hpp"
#include "armkit/planning/planner.hpp"
#include "armkit/planning/timed_path.hpp"

#include "armkit/task/pick_place.hpp"
#include "armkit/task/scenario.hpp"

#include "armkit/control/constant_pid.hpp"
#include "armkit/control/controller.hpp"
#include "armkit/control/executor.hpp"
#include "armkit/control/fixed_point.hpp"
#include "armkit/control/hardware_interface.hpp"
#include "armkit/control/pid.hpp"
#include "armkit/control/safety.hpp"
#include "armkit/control/servo_calibration.hpp"
#include "armkit/control/servo_model.hpp"

#include "armkit/sim/sim_arm.hpp"

#include "armkit/drivers/device_clock.hpp"
#include "armkit/drivers/protocol.hpp"
#include "armkit/drivers/serial_driver.hpp"

#include "armkit/execution/rig.hpp"

#include "armkit/view/view.hpp"

#include "armkit/hil/avr_hil.hpp"
