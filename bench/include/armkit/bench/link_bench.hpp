#pragma once
/// @file
/// `link-bench`: the serial link and the firmware measured through the real protocol bytes, in
/// the emulator (simavr, lockstep, MCU time) or on a board's port (real time): clean stream rates,
/// command → ACK latency, loop timing, corrupted frames accepted, stream loss → hold, e-stop →
/// outputs off, and the shipped plan through the firmware against the pure simulation.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace armkit::bench {

/// What `run_link_bench` runs: `hil` or a `port`, not both.
struct LinkBenchSettings {
  bool hil = false;           ///< in the emulator, lockstep
  std::filesystem::path elf;  ///< firmware ELF (with `hil`)
  std::string port;           ///< a board, or the pty of `armkit hil`, in real time
  int baud = 1000000;
  long frames = 100000;   ///< frames for the corruption test, 100..1e7
  double corrupt = 0.01;  ///< fraction of bytes corrupted, 0..0.2
  bool quick = false;     ///< smoke mode: short runs
};

/// What `run_link_bench` measured; NaN where a figure was not measured.
struct LinkBenchResult {
  bool emulator = false;  ///< measured in the emulator (e-stop and tracking too)
  double loop_max_us = 0, loop_avg_us = 0, cpu_load_pct = 0;
  double setpoint_hz = 0, telemetry_hz = 0;
  std::uint64_t clean_errors = 0;
  std::vector<double> acks_ms;  ///< command → ACK latencies (ms)
  long frames = 0;
  std::uint64_t accepted = 0, intact = 0, rejected = 0;
  long long corrupted_accepted = 0;
  double hold_ms = 0, estop_ms = 0;
  double hil_err = 0, sim_err = 0;  ///< worst joint tracking errors (rad)
  std::string hil_fault;
  double mcu_time_s = 0;
  std::uint64_t mcu_resets = 0;
  double wall_s = 0;
};

/// @throws InvalidArgument unless exactly one of `hil` and `port` is given and `frames` and
/// `corrupt` are in range.
void check_link_bench_settings(const LinkBenchSettings& settings);

/// Runs the measurements. @throws as `check_link_bench_settings`; Error when the firmware does
/// not answer.
LinkBenchResult run_link_bench(const LinkBenchSettings& settings);

/// Prints the report to stdout.
void print_link_bench(const LinkBenchSettings& settings, const LinkBenchResult& result);

/// The results as JSON text.
std::string link_bench_json(const LinkBenchSettings& settings, const LinkBenchResult& result);

}  // namespace armkit::bench
