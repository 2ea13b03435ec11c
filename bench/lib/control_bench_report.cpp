// control-bench's report: Table 1's cells, the printed report beside the paper, the JSON and the
// figures page.

#include <array>
#include <cmath>
#include <cstdio>

#include "armkit/bench/control_bench.hpp"
#include "control_bench_common.hpp"
#include "json.hpp"

namespace armkit::bench {
namespace {

using namespace control_detail;

using nlohmann::json;

/// Table 1's figures from the paper: average error (cm), overshoot (%), recovery (s).
const std::map<ControllerKind, std::array<double, 3>> kPaperTable1 = {
    {ControllerKind::kOpenLoop, {3.4, 12.6, 3.2}},
    {ControllerKind::kPid, {1.1, 4.8, 1.6}},
    {ControllerKind::kHybrid, {0.9, 3.3, 1.4}}};
constexpr double kPaperRepeatMm = 12.0;    // Figure 2: mean deviation below 1.2 cm
constexpr double kPaperTrackingDeg = 5.0;  // Figure 4: within 5° on all joints
constexpr double kPaperPayloadKg = 0.85;   // vibration noticed beyond 850 g at full extension
constexpr double kPaperUptimePct = 98.7;   // over 10 consecutive cycles

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

// NaN (not settled, no limit within the sweep) as JSON null.
json num(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

std::vector<Vec3> flat(const std::vector<std::vector<Vec3>>& v) {
  std::vector<Vec3> out;
  for (const auto& r : v) out.insert(out.end(), r.begin(), r.end());
  return out;
}

PositionSpread repeat_of(const ControlBenchResult& res, ControllerKind k) {
  return repeatability(res.runs.at(k).front().actual);
}

PositionSpread accuracy_of(const ControlBenchResult& res, ControllerKind k) {
  const auto& r = res.runs.at(k).front();
  return accuracy(flat(r.actual), flat(r.target));
}

// Accuracy over every unit's runs.
PositionSpread accuracy_across_units(const ControlBenchResult& res, ControllerKind k) {
  std::vector<Vec3> act, tgt;
  for (const auto& r : res.runs.at(k)) {
    const auto a = flat(r.actual), t = flat(r.target);
    act.insert(act.end(), a.begin(), a.end());
    tgt.insert(tgt.end(), t.begin(), t.end());
  }
  return accuracy(act, tgt);
}

double uptime(const ControlBenchResult& res) {
  return uptime_pct(res.uptime_operating_s, res.uptime_down_s);
}

double tracking_max_deg(const ControlBenchResult& res, ControllerKind k) {
  return res.tracking.at(k).max_error_rad.maxCoeff() * kDeg;
}

json spread_json(const PositionSpread& s) {
  auto axis = [](const AxisSpread& a) {
    return json{{"mean", 1e3 * a.mean}, {"spread", 1e3 * a.spread}};
  };
  return {{"mean_mm", 1e3 * s.mean},
          {"max_mm", 1e3 * s.max},
          {"samples", s.samples},
          {"per_axis_mm", {{"x", axis(s.x)}, {"y", axis(s.y)}, {"z", axis(s.z)}}}};
}

// `--driver hil`: the place error over the HIL runs (cm), NaN when a run stopped.
double hil_error_cm(const HilPickPlace& h) {
  return h.completed ? mean(h.error_mm) / 10.0 : std::nan("");
}

void print_hil(const ControlBenchSettings& o, const ControlBenchResult& res) {
  std::printf(
      "\nHIL — the firmware's own controllers on the device, in the emulator in lockstep with the "
      "nominal simulated arm (unit 1); the pick-and-place carrying %s, %d run(s) each; the step, "
      "push and tracking path with %.2f kg; the simulated host's unit 1 beside it:\n",
      res.hil_payload.c_str(), std::min(o.trials, kHilTable1Runs), o.payload);
  std::printf("Table 1 HIL %-10s %22s %22s %22s   %s\n", "control", "error cm (sim; paper)",
              "overshoot % (sim; p.)", "recovery s (sim; p.)", "push recovery s, worst TCP mm");
  for (auto k : kKinds) {
    const auto it = res.hil.find(k);
    if (it == res.hil.end()) continue;
    const HilPickPlace& h = it->second;
    const ControlStepResult& st = res.hil_steps.at(k);
    const auto& pa = kPaperTable1.at(k);
    const ControlStepResult& sim_st = res.steps.at(k).front();
    std::printf(
        "            %-10s %7s (%5.3f; %4.1f) %7.2f (%5.2f; %4.1f) %7s (%5s; %4.1f)   %s, %.1f%s\n",
        to_string(k), fixed(hil_error_cm(h), 3).c_str(),
        mean(res.runs.at(k).front().error_mm) / 10.0, pa[0], st.step.overshoot_pct,
        sim_st.step.overshoot_pct, pa[1], fixed(st.step.settling_s, 3).c_str(),
        fixed(sim_st.step.settling_s, 3).c_str(), pa[2], fixed(st.push_recovery_s, 3).c_str(),
        h.max_tcp_error_mm, h.following_warning ? " (following warning)" : "");
    if (!h.completed) std::printf("              stopped: %s\n", h.fault.c_str());
  }
  const auto pid = res.hil.find(ControllerKind::kPid);
  if (pid != res.hil.end() && !pid->second.place_error_m.empty()) {
    const PositionSpread r = repeatability(pid->second.place_error_m);
    std::printf(
        "Figure 2 HIL (PID, %zu runs): mean deviation %.3f mm (X %.3f, Y %.3f, Z %.3f), max %.3f; "
        "paper < %.0f mm\n",
        pid->second.place_error_m.size(), 1e3 * r.mean, 1e3 * r.x.mean, 1e3 * r.y.mean,
        1e3 * r.z.mean, 1e3 * r.max, kPaperRepeatMm);
  }
  for (auto k : kKinds) {
    const auto st = res.hil_steps.find(k);
    const auto tr = res.hil_tracking.find(k);
    if (st == res.hil_steps.end() || tr == res.hil_tracking.end()) continue;
    std::printf(
        "Figures 3 and 4 HIL %-10s step overshoot %.2f %%, settling %s s; tracking worst %.2f° "
        "(sim %.2f°; paper within %.0f°)\n",
        to_string(k), st->second.step.overshoot_pct, fixed(st->second.step.settling_s, 3).c_str(),
        tr->second.max_error_rad.maxCoeff() * kDeg, tracking_max_deg(res, k), kPaperTrackingDeg);
  }
}

json hil_json(const ControlBenchSettings& o, const ControlBenchResult& res) {
  json rows = json::array(), fig3 = json::object(), fig4 = json::object();
  for (auto k : kKinds) {
    const auto it = res.hil.find(k);
    if (it == res.hil.end()) continue;
    const HilPickPlace& h = it->second;
    const ControlStepResult& st = res.hil_steps.at(k);
    const auto& pa = kPaperTable1.at(k);
    rows.push_back(
        {{"controller", to_string(k)},
         {"controller_location", "device"},
         {"completed", h.completed},
         {"fault", h.fault},
         {"error_cm", num(hil_error_cm(h))},
         {"overshoot_pct", st.step.overshoot_pct},
         {"recovery_s", num(st.step.settling_s)},
         {"push_recovery_s", num(st.push_recovery_s)},
         {"places_mm", h.error_mm},
         {"runs", h.place_error_m.size()},
         {"max_tcp_error_mm", h.max_tcp_error_mm},
         {"following_warning", h.following_warning},
         {"sim_error_cm", mean(res.runs.at(k).front().error_mm) / 10.0},
         {"sim_overshoot_pct", res.steps.at(k).front().step.overshoot_pct},
         {"sim_recovery_s", num(res.steps.at(k).front().step.settling_s)},
         {"paper", {{"error_cm", pa[0]}, {"overshoot_pct", pa[1]}, {"recovery_s", pa[2]}}},
         {"wall_s", h.wall_s}});
    fig3[to_string(k)] = {{"overshoot_pct", st.step.overshoot_pct},
                          {"settling_s", num(st.step.settling_s)}};
    const auto tr = res.hil_tracking.find(k);
    if (tr != res.hil_tracking.end())
      fig4[to_string(k)] = {{"max_error_deg", tr->second.max_error_rad.maxCoeff() * kDeg},
                            {"sim_max_error_deg", tracking_max_deg(res, k)}};
  }
  json out = {{"table1", rows},
              {"payload", res.hil_payload},
              {"step_payload_kg", o.payload},
              {"lockstep", true},
              {"fig3", fig3},
              {"fig4", fig4},
              {"paper", {{"repeat_mm", kPaperRepeatMm}, {"tracking_deg", kPaperTrackingDeg}}}};
  const auto pid = res.hil.find(ControllerKind::kPid);
  if (pid != res.hil.end() && !pid->second.place_error_m.empty())
    out["fig2"] = spread_json(repeatability(pid->second.place_error_m));
  return out;
}

}  // namespace

Table1Row table1_row(const ControlBenchResult& res, ControllerKind k) {
  Table1Row row;
  const auto& steps = res.steps.at(k);
  const auto& runs = res.runs.at(k);
  const double n = static_cast<double>(steps.size());
  for (std::size_t u = 0; u < steps.size(); ++u) {
    const double err = mean(runs[u].error_mm) / 10.0;
    const auto& s = steps[u];
    row.error_cm += err / n;
    row.overshoot_pct += s.step.overshoot_pct / n;
    row.recovery_s += s.step.settling_s / n;
    row.push_recovery_s += s.push_recovery_s / n;
    row.push_deflection_deg += s.push_deflection_deg / n;
    row.error_cm_worst = std::max(row.error_cm_worst, err);
    row.overshoot_pct_worst = std::max(row.overshoot_pct_worst, s.step.overshoot_pct);
    // NaN (a unit not settled) stays NaN.
    if (std::isnan(s.step.settling_s)) ++row.units_not_settled;
    row.recovery_s_worst =
        u == 0 ? s.step.settling_s : std::max(row.recovery_s_worst, s.step.settling_s);
    if (row.units_not_settled > 0) row.recovery_s_worst = std::nan("");
  }
  return row;
}

void print_control_bench(const ControlBenchSettings& o, const ControlBenchResult& res) {
  std::printf(
      "control-bench on the %s arm, %d unit%s (calibration: %s), %.2f kg at the tool (PID is "
      "the paper's controller; hybrid beside it)\n\n",
      o.arm.c_str(), o.units, o.units == 1 ? "" : "s", res.calibration.c_str(), o.payload);
  std::printf("Table 1 — %-10s %20s %20s %20s %22s\n", "control", "avg error cm (paper)",
              "overshoot % (paper)", "recovery s (paper)", "push: recovery s (°)");
  for (auto k : kKinds) {
    const auto& pa = kPaperTable1.at(k);
    const Table1Row r = table1_row(res, k);
    std::printf("          %-10s %13.3f (%4.1f) %13.2f (%4.1f) %13s (%4.1f) %15.3f (%4.2f)\n",
                to_string(k), r.error_cm, pa[0], r.overshoot_pct, pa[1],
                fixed(r.recovery_s, 3).c_str(), pa[2], r.push_recovery_s, r.push_deflection_deg);
    if (r.units_not_settled > 0)
      std::printf("          %-10s the step did not settle within 3 s on %d unit(s)\n", "",
                  r.units_not_settled);
    if (o.units > 1)
      std::printf("          %-10s worst unit: %.3f cm, %.2f %%, %s s\n", "", r.error_cm_worst,
                  r.overshoot_pct_worst, fixed(r.recovery_s_worst, 3).c_str());
  }
  std::printf(
      "  recovery = the ±2 %% settling time of the joint-2 step (the paper's PID 1.6 s is "
      "its Figure 3 settling); push: from the end of a 0.3 s push back within 0.5°, (how far "
      "it pushed)\n");
  for (auto k : {ControllerKind::kPid, ControllerKind::kHybrid}) {
    const PositionSpread rep = repeat_of(res, k), acc = accuracy_of(res, k);
    std::printf(
        "\nFigure 2 (%s) — %d runs back to back on unit 1, %d places: deviation from the "
        "runs' mean, mean (spread) mm: X %.3f (%.3f), Y %.3f (%.3f), Z %.3f (%.3f); mean %.3f, "
        "max %.3f\n  accuracy (against the planned place): X %.2f, Y %.2f, Z %.2f, mean %.2f mm; "
        "paper: mean deviation < 12 mm\n",
        to_string(k), o.trials, rep.samples, 1e3 * rep.x.mean, 1e3 * rep.x.spread, 1e3 * rep.y.mean,
        1e3 * rep.y.spread, 1e3 * rep.z.mean, 1e3 * rep.z.spread, 1e3 * rep.mean, 1e3 * rep.max,
        1e3 * acc.x.mean, 1e3 * acc.y.mean, 1e3 * acc.z.mean, 1e3 * acc.mean);
  }
  std::printf(
      "\nFigure 3 — joint-2 step 30° up at full extension (shoulder %.1f°, elbow %.1f°; the "
      "upper arm is horizontal at %.1f°), unit 1:\n",
      res.extended_deg[1], res.extended_deg[2], res.shoulder_horizontal_rad * kDeg);
  for (auto k : kKinds) {
    const auto& s = res.steps.at(k).front();
    std::printf("  %-10s overshoot %6.2f %%, settling %s s, final error %.3f°\n", to_string(k),
                s.step.overshoot_pct, fixed(s.step.settling_s, 3).c_str(), s.final_error_deg);
  }
  std::printf("  paper (PID): overshoot 4.8 %%, settling 1.6 s\n");
  std::printf(
      "\nFigure 4 — multi-point path (6 waypoints, %.2f s), worst error per joint (deg):\n"
      "  %-10s",
      res.tracking_duration_s, "controller");
  for (const auto& j : res.joints) std::printf(" %11s", j.c_str());
  std::printf("\n");
  for (auto k : kKinds) {
    std::printf("  %-10s", to_string(k));
    const VecX& e = res.tracking.at(k).max_error_rad;
    for (Eigen::Index i = 0; i < e.size(); ++i) std::printf(" %11.3f", e[i] * kDeg);
    std::printf("\n");
  }
  std::printf("  paper: within 5° on all joints\n");
  std::printf(
      "\nPayload at full extension: oscillation of joints 4 and 5 (peak to peak, deg) and the "
      "worst droop (deg);\n  limit: the last payload before j4 or j5 passes %.1f° or a joint "
      "droops beyond %.1f°\n  %8s %28s %28s\n",
      kOscillationThresholdDeg, kDroopLimitDeg, "kg", "pid j4 / j5 / droop",
      "hybrid j4 / j5 / droop");
  const auto& ps = res.payload_sweep.at(ControllerKind::kPid);
  const auto& hs = res.payload_sweep.at(ControllerKind::kHybrid);
  for (std::size_t i = 0; i < ps.size(); ++i)
    std::printf("  %8.2f %8.3f / %7.3f / %7.2f %8.3f / %7.3f / %7.2f\n", ps[i].payload_kg,
                ps[i].oscillation_deg[0], ps[i].oscillation_deg[1], ps[i].droop_deg,
                hs[i].oscillation_deg[0], hs[i].oscillation_deg[1], hs[i].droop_deg);
  auto limit = [&](ControllerKind k) {
    const auto r = res.payload_limit_reason.find(k);
    return fixed(res.payload_limit_kg.at(k), 2) + " kg" +
           (r == res.payload_limit_reason.end() ? " (within it over the sweep)"
                                                : " (then " + r->second + ")");
  };
  std::printf("  limit: pid %s, hybrid %s; paper: 0.85 kg\n", limit(ControllerKind::kPid).c_str(),
              limit(ControllerKind::kHybrid).c_str());
  std::printf("\nUptime (PID) over %d consecutive cycles: %.2f %% (paper: 98.7 %% over 10)\n",
              res.uptime_cycles, uptime(res));
  std::printf("Thermal soak (PID, %.2f kg): %zu cycles, hottest servo %.1f °C, ended: %s\n",
              o.payload, res.soak_cycles.size(), res.soak_hottest_c.back(), res.soak_end.c_str());
  const double rtf = res.wall_s > 0 ? res.sim_s / res.wall_s : 0;
  std::printf("\nSimulation: %.1f s of arm time in %.2f s wall, %.0f× real time\n", res.sim_s,
              res.wall_s, rtf);
  if (!res.hil.empty()) print_hil(o, res);
}

std::string control_bench_json(const ControlBenchSettings& o, const ControlBenchResult& res) {
  json out;
  out["robot"] = "mega6";
  out["arm"] = o.arm;
  out["units"] = o.units;
  out["calibration"] = res.calibration;
  if (o.arm == "as-built") out["seed"] = o.seed;
  out["unit_labels"] = res.unit_labels;
  out["payload_kg"] = o.payload;
  out["trials"] = o.trials;
  out["headline_controller"] = "pid";
  json t1 = json::array();
  for (auto k : kKinds) {
    const auto& pa = kPaperTable1.at(k);
    const Table1Row r = table1_row(res, k);
    json by_unit = json::array();
    for (const auto& u : res.runs.at(k)) by_unit.push_back(mean(u.error_mm) / 10.0);
    t1.push_back({{"controller", to_string(k)},
                  {"error_cm", r.error_cm},
                  {"overshoot_pct", r.overshoot_pct},
                  {"recovery_s", num(r.recovery_s)},
                  {"paper", {{"error_cm", pa[0]}, {"overshoot_pct", pa[1]}, {"recovery_s", pa[2]}}},
                  {"worst_unit",
                   {{"error_cm", r.error_cm_worst},
                    {"overshoot_pct", r.overshoot_pct_worst},
                    {"recovery_s", num(r.recovery_s_worst)}}},
                  {"error_cm_by_unit", by_unit},
                  {"units_not_settled", r.units_not_settled},
                  {"push_recovery_s", num(r.push_recovery_s)},
                  {"push_deflection_deg", r.push_deflection_deg}});
  }
  out["table1"] = t1;
  auto fig2 = [&](ControllerKind k) {
    json f = spread_json(repeat_of(res, k));
    f["controller"] = to_string(k);
    f["runs"] = o.trials;
    f["accuracy"] = spread_json(accuracy_of(res, k));
    f["accuracy_across_units"] = spread_json(accuracy_across_units(res, k));
    return f;
  };
  out["fig2"] = fig2(ControllerKind::kPid);
  out["fig2"]["paper"] = {{"mean_mm", kPaperRepeatMm}};
  out["fig2"]["hybrid"] = fig2(ControllerKind::kHybrid);
  auto fig3 = [&](ControllerKind k) {
    const auto& s = res.steps.at(k).front();
    return json{{"controller", to_string(k)},
                {"overshoot_pct", s.step.overshoot_pct},
                {"settling_s", num(s.step.settling_s)},
                {"final_error_deg", s.final_error_deg}};
  };
  out["fig3"] = fig3(ControllerKind::kPid);
  out["fig3"]["joint"] = res.joints[1];
  out["fig3"]["step_deg"] = 30.0;
  out["fig3"]["pose_deg"] = res.extended_deg;
  out["fig3"]["paper"] = {{"overshoot_pct", 4.8}, {"settling_s", 1.6}};
  out["fig3"]["hybrid"] = fig3(ControllerKind::kHybrid);
  out["fig3"]["open-loop"] = fig3(ControllerKind::kOpenLoop);
  auto fig4 = [&](ControllerKind k) {
    json pj = json::object();
    const VecX& e = res.tracking.at(k).max_error_rad;
    for (std::size_t i = 0; i < res.joints.size(); ++i)
      pj[res.joints[i]] = e[static_cast<Eigen::Index>(i)] * kDeg;
    return json{{"controller", to_string(k)},
                {"max_error_deg", tracking_max_deg(res, k)},
                {"per_joint_deg", pj}};
  };
  out["fig4"] = fig4(ControllerKind::kPid);
  out["fig4"]["duration_s"] = res.tracking_duration_s;
  out["fig4"]["paper"] = {{"max_error_deg", kPaperTrackingDeg}};
  out["fig4"]["hybrid"] = fig4(ControllerKind::kHybrid);
  out["fig4"]["open-loop"] = fig4(ControllerKind::kOpenLoop);
  out["payload_limit_kg"] = num(res.payload_limit_kg.at(ControllerKind::kPid));
  json sweep = json::object();
  for (auto k : {ControllerKind::kPid, ControllerKind::kHybrid}) {
    json pts = json::array();
    for (const auto& p : res.payload_sweep.at(k))
      pts.push_back(
          {{"payload_kg", p.payload_kg},
           {"oscillation_deg",
            {{res.joints[3], p.oscillation_deg[0]}, {res.joints[4], p.oscillation_deg[1]}}},
           {"droop_deg", p.droop_deg}});
    const auto reason = res.payload_limit_reason.find(k);
    sweep[to_string(k)] = {
        {"limit_kg", num(res.payload_limit_kg.at(k))},
        {"limit_reason", reason == res.payload_limit_reason.end() ? "" : reason->second},
        {"sweep", pts}};
  }
  out["payload"] = {{"controller", "pid"},
                    {"criterion",
                     "holding at full extension: joint 4 or 5 oscillates beyond threshold_deg "
                     "(peak to peak about the trend), or a joint droops beyond droop_limit_deg"},
                    {"threshold_deg", kOscillationThresholdDeg},
                    {"droop_limit_deg", kDroopLimitDeg},
                    {"paper_kg", kPaperPayloadKg},
                    {"controllers", sweep}};
  out["uptime_pct"] = uptime(res);
  out["uptime"] = {{"controller", "pid"},
                   {"cycles", res.uptime_cycles},
                   {"operating_s", res.uptime_operating_s},
                   {"down_s", res.uptime_down_s},
                   {"paper_pct", kPaperUptimePct}};
  json temps = json::object();
  for (std::size_t i = 0; i < res.joints.size(); ++i)
    temps[res.joints[i]] = res.soak_temperatures_c[i];
  out["thermal"] = {{"controller", "pid"},
                    {"cycles", res.soak_cycles.size()},
                    {"hottest_c", res.soak_hottest_c.back()},
                    {"end", res.soak_end},
                    {"temperatures_c", temps}};
  out["realtime_factor"] = res.wall_s > 0 ? res.sim_s / res.wall_s : 0;
  out["driver"] = o.driver;
  if (!res.hil.empty()) out["hil"] = hil_json(o, res);
  return out.dump(2) + "\n";
}

}  // namespace armkit::bench
