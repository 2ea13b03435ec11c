#pragma once
// Private to the control-bench sources: `--driver hil`, the paper's experiments with the firmware's
// own controllers in the emulator (control_bench_hil.cpp).

#include "armkit/bench/control_bench.hpp"

namespace armkit::bench::control_detail {

/// Figure 4's path (control_bench.cpp): six joint-space waypoints timed at half the limits.
Plan tracking_plan(const Mega6Rig& rig);

/// `--driver hil`, after the simulated runs (`res.extended_deg` known): Table 1 (the pick-and-place
/// `min(trials, kHilTable1Runs)` times per controller with the scenario's objects, the step and the
/// push), Figure 3 (the step) and Figure 4 (the tracking path), each controller on the device, the
/// emulator in lockstep with the simulated arm. @throws Error when the emulator cannot start.
void run_hil_experiments(const ControlBenchSettings& settings, const Mega6Rig& rig,
                         ControlBenchResult& res);

}  // namespace armkit::bench::control_detail
