// `traj-bench` (BENCHMARKS.md §3).

#include "armkit/bench/traj_bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>
#include "json.hpp"

#include "armkit/bench/stats.hpp"
#include "armkit/core/error.hpp"
#include "armkit/core/paths.hpp"
#include "armkit/core/random.hpp"
#include "armkit/kinematics/chain.hpp"
#include "armkit/model/load.hpp"
#include "armkit/task/pick_place.hpp"
#include "armkit/task/scenario.hpp"
#include "armkit/trajectory/spline_timing.hpp"
#include "armkit/trajectory/time_optimal.hpp"

namespace armkit::bench {
namespace {

using nlohmann::json;

using Rng = SplitMix64;

constexpr std::uint64_t kSeed = 20261214;
constexpr double kDenseStep = 0.5;  // rad, max-norm step of the densified random path set

struct BenchPath {
  std::string set;   // path-set name
  std::string name;  // path name
  MatX waypoints;    // dof × n
  TrajectoryLimits limits;
  double closed_form = -1.0;  // closed-form optimal duration (s), < 0 when none
};

KinematicChainPtr mega6_chain() {
  const auto file = resolve_robot_argument("mega6");
  if (!file) throw FileError("mega6: the reference arm's URDF was not found (set ARMKIT_DATA_DIR)");
  LoadOptions o;
  o.require_meshes = false;
  const RobotModelPtr m = load_robot(*file, o);
  const std::string tip = m->find_link("tool0") ? "tool0" : "flange";
  return KinematicChain::extract(m, m->link(m->root_link()).name, tip);
}

MatX densify_polyline(const MatX& P, double step) {
  std::vector<VecX> pts{P.col(0)};
  for (Eigen::Index i = 0; i + 1 < P.cols(); ++i) {
    const VecX d = P.col(i + 1) - P.col(i);
    const int k = std::max(1, static_cast<int>(std::ceil(d.cwiseAbs().maxCoeff() / step)));
    for (int s = 1; s <= k; ++s) pts.push_back(P.col(i) + d * (static_cast<double>(s) / k));
  }
  MatX out(P.rows(), static_cast<Eigen::Index>(pts.size()));
  for (size_t i = 0; i < pts.size(); ++i) out.col(static_cast<Eigen::Index>(i)) = pts[i];
  return out;
}

std::vector<BenchPath> builtin_paths(bool smoke) {
  std::vector<BenchPath> out;
  // Closed-form single-joint moves: (distance rad, velocity rad/s, acceleration rad/s²).
  const double cf[][3] = {{0.718599, 4.54, 28.0}, {2.0, 1.5, 5.0},      {1.0, 0.5, 10.0},
                          {0.05, 4.54, 28.0},     {-1.2, 2.967, 9.948}, {3.14159, 5.585, 20.07}};
  for (const auto& c : cf) {
    BenchPath p;
    p.set = "closed_form";
    char nm[96];
    std::snprintf(nm, sizeof nm, "d=%g v=%g a=%g", c[0], c[1], c[2]);
    p.name = nm;
    p.waypoints = MatX::Zero(1, 2);
    p.waypoints(0, 1) = c[0];
    p.limits.joint_names = {"j"};
    p.limits.velocity = VecX::Constant(1, c[1]);
    p.limits.acceleration = VecX::Constant(1, c[2]);
    p.closed_form = rest_to_rest_time(c[0], c[1], c[2]);
    out.push_back(p);
  }
  const KinematicChainPtr chain = mega6_chain();
  const TrajectoryLimits L = limits_from_chain(*chain);
  const int dof = chain->dof();
  Rng rng{kSeed};
  const int count = smoke ? 6 : 40;
  for (int r = 0; r < count; ++r) {
    // 4–20 waypoints; in the smoke run the sizes cycle so that 20 is included.
    const int n = smoke ? (r % 2 == 0 ? 20 : 4 + 3 * r) : 4 + static_cast<int>(rng.uniform() * 17);
    MatX P(dof, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < dof; ++j)
        P(j, i) = chain->lower()[j] + rng.uniform() * (chain->upper()[j] - chain->lower()[j]);
    out.push_back({"random6_raw", "seed" + std::to_string(r) + "_n" + std::to_string(n), P, L});
    const MatX D = densify_polyline(P, kDenseStep);
    out.push_back(
        {"random6_dense", "seed" + std::to_string(r) + "_n" + std::to_string(D.cols()), D, L});
  }
  // Planner paths: the transits of the shipped mega6 scenarios (OMPL, shortcut, seed 1), timed here
  // with mega6's full limits.
  {
    std::vector<std::filesystem::path> files;
    const auto dir = data_dir() / "scenarios" / "mega6";
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(dir, ec))
      if (e.path().extension() == ".yaml") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    if (smoke && files.size() > 1) files.resize(1);
    for (const auto& f : files) {
      const Scenario sc = load_scenario(f);
      ScenarioPlanOptions po;
      po.seed = 1;
      po.validate = false;
      const Plan plan = plan_scenario(sc, po);
      int k = 0;
      for (const auto& seg : plan.segments) {
        if (seg.kind != SegmentKind::kTransit || seg.waypoints.size() < 2) continue;
        MatX P(dof, static_cast<Eigen::Index>(seg.waypoints.size()));
        for (size_t i = 0; i < seg.waypoints.size(); ++i)
          P.col(static_cast<Eigen::Index>(i)) = seg.waypoints[i].head(dof);
        out.push_back({"planner", f.stem().string() + "_transit" + std::to_string(k++), P, L});
      }
    }
  }
  // Edge cases at mega6's limits.
  VecX a(dof), b(dof), c(dof);
  a << 0.1, -0.4, 0.3, 0.9, -1.0, 0.2;
  b << 1.2, 0.5, -0.6, -0.3, 0.8, -1.1;
  c << -0.7, 1.0, 0.9, 0.4, 0.1, 0.6;
  auto cols = [dof](std::initializer_list<VecX> v) {
    MatX m(dof, static_cast<Eigen::Index>(v.size()));
    Eigen::Index i = 0;
    for (const VecX& x : v) m.col(i++) = x;
    return m;
  };
  VecX tiny = b, small = b, still = c;
  tiny[0] += 1e-9;
  small += VecX::Constant(dof, 1e-6);
  still[2] = a[2];
  VecX b_still = b;
  b_still[2] = a[2];
  VecX rev = a;
  rev[0] = -a[0];
  out.push_back({"edge", "repeated_waypoints", cols({a, a, b, b, b, c, c}), L});
  out.push_back({"edge", "tiny_segment_1e-9", cols({a, b, tiny, c}), L});
  out.push_back({"edge", "small_segment_1e-6", cols({a, b, small, c}), L});
  out.push_back({"edge", "reversal_180", cols({a, b, a}), L});
  out.push_back({"edge", "reversal_single_joint", cols({a, rev, a, rev}), L});
  out.push_back({"edge", "joint_not_moving", cols({a, b_still, still}), L});
  out.push_back({"edge", "single_waypoint", cols({b}), L});
  out.push_back({"edge", "all_identical", cols({c, c, c}), L});
  out.push_back({"edge", "collinear_points", densify_polyline(cols({a, b}), 0.05), L});
  out.push_back({"edge", "two_waypoints", cols({a, c}), L});
  VecX lo = chain->lower(), hi = chain->upper();
  out.push_back({"edge", "full_range", cols({lo, hi, lo}), L});
  return out;
}

TrajectoryLimits limits_from_json(const json& j, int dof, const std::string& file) {
  TrajectoryLimits L;
  if (j.contains("robot")) {
    const auto path = resolve_robot_argument(j.at("robot").get<std::string>());
    if (!path)
      throw FileError(file + ": robot '" + j.at("robot").get<std::string>() + "' not found");
    LoadOptions o;
    o.require_meshes = false;
    const RobotModelPtr m = load_robot(*path, o);
    L = limits_from_chain(*KinematicChain::extract(
        m, m->link(m->root_link()).name, m->find_link("tool0") ? "tool0" : m->links().back().name));
  } else {
    const auto v = j.at("limits").at("velocity").get<std::vector<double>>();
    const auto a = j.at("limits").at("acceleration").get<std::vector<double>>();
    L.velocity = Eigen::Map<const VecX>(v.data(), static_cast<Eigen::Index>(v.size()));
    L.acceleration = Eigen::Map<const VecX>(a.data(), static_cast<Eigen::Index>(a.size()));
  }
  if (L.dof() != dof)
    throw InvalidArgument(file + ": paths have " + std::to_string(dof) + " joints, limits " +
                          std::to_string(L.dof()));
  return L;
}

// A path file: {"robot": "mega6"} or {"limits": {"velocity": [...], "acceleration": [...]}}, and
// "paths": [[[q0...], [q1...], ...], ...] (each path a list of waypoints).
std::vector<BenchPath> file_paths(const std::string& file) {
  std::ifstream f(file);
  if (!f) throw FileError(file + ": cannot open");
  json j;
  try {
    j = json::parse(f);
  } catch (const json::parse_error& e) {
    throw ParseError({file, 0, 0}, e.what());
  }
  std::vector<BenchPath> out;
  try {
    int i = 0;
    for (const json& p : j.at("paths")) {
      const auto pts = p.get<std::vector<std::vector<double>>>();
      if (pts.empty()) throw InvalidArgument(file + ": path " + std::to_string(i) + " is empty");
      const int dof = static_cast<int>(pts[0].size());
      MatX P(dof, static_cast<Eigen::Index>(pts.size()));
      for (size_t c = 0; c < pts.size(); ++c) {
        if (static_cast<int>(pts[c].size()) != dof)
          throw InvalidArgument(file + ": path " + std::to_string(i) + ", waypoint " +
                                std::to_string(c) + ": expected " + std::to_string(dof) +
                                " values, found " + std::to_string(pts[c].size()));
        for (int r = 0; r < dof; ++r)
          P(r, static_cast<Eigen::Index>(c)) = pts[c][static_cast<size_t>(r)];
      }
      out.push_back({"file", file + "#" + std::to_string(i), P, limits_from_json(j, dof, file)});
      ++i;
    }
  } catch (const json::exception& e) {
    throw ParseError({file, 0, 0}, e.what());
  }
  return out;
}

// Euclidean joint-space distance from q to the polyline through P (rad).
double distance_to_polyline(const VecX& q, const MatX& P) {
  double best = (q - P.col(0)).norm();
  for (Eigen::Index i = 0; i + 1 < P.cols(); ++i) {
    const VecX d = P.col(i + 1) - P.col(i);
    const double dd = d.squaredNorm();
    const double u = dd > 0.0 ? std::clamp((q - P.col(i)).dot(d) / dd, 0.0, 1.0) : 0.0;
    best = std::min(best, (q - P.col(i) - u * d).norm());
  }
  return best;
}

double deviation_from_polyline(const CubicTrajectory& t, const MatX& P) {
  if (t.num_segments() == 0) return distance_to_polyline(t.position_at(0.0), P);
  double dev = 0.0;
  const int samples = 2000;
  VecX q(t.dof()), v(t.dof()), a(t.dof());
  for (int i = 0; i <= samples; ++i) {
    t.evaluate(t.duration() * i / samples, q, v, a);
    dev = std::max(dev, distance_to_polyline(q, P));
  }
  return dev;
}

// The trajectory starts and ends at the first and last waypoints with zero velocity.
bool endpoints_ok(const CubicTrajectory& t, const MatX& P) {
  if (t.empty()) return false;
  const int last = t.num_knots() - 1;
  const double pos_tol = 1e-9 * (1.0 + P.cwiseAbs().maxCoeff());
  return (t.knot_position(0) - P.col(0)).cwiseAbs().maxCoeff() <= pos_tol &&
         (t.knot_position(last) - P.col(P.cols() - 1)).cwiseAbs().maxCoeff() <= pos_tol &&
         t.knot_velocity(0).cwiseAbs().maxCoeff() <= 1e-9 &&
         t.knot_velocity(last).cwiseAbs().maxCoeff() <= 1e-9;
}

json stats_json(const TrajSetStats& s, const std::string& method) {
  const auto& ratios = s.ratios;
  json j = {{"method", method},
            {"paths", s.paths},
            {"duration_ratio_median", percentile(ratios, 0.5)},
            {"duration_ratio_p95", percentile(ratios, 0.95)},
            {"duration_ratio_max",
             ratios.empty() ? std::nan("") : *std::max_element(ratios.begin(), ratios.end())},
            {"max_violation", s.max_violation},
            {"max_deviation_rad", s.max_deviation},
            {"median_compute_ms", percentile(s.ms, 0.5)},
            {"p99_compute_ms", percentile(s.ms, 0.99)},
            {"failures", s.failures},
            {"total_duration_s", 0.0},
            {"reference_grid_change_max", s.max_grid_change},
            {"max_path_deviation_from_raw_spline_rad", s.max_path_deviation}};
  double total = 0.0;
  for (double d : s.durations) total += d;
  j["total_duration_s"] = total;
  if (!s.ms20.empty()) {
    j["median_compute_ms_20_waypoints"] = percentile(s.ms20, 0.5);
    j["p99_compute_ms_20_waypoints"] = percentile(s.ms20, 0.99);
  }
  j["references_not_converged"] = s.reference_unconverged;
  for (auto& [k, v] : j.items())
    if (v.is_number_float() && !std::isfinite(v.get<double>())) v = nullptr;
  return j;
}

double sum(const std::vector<double>& v) {
  double t = 0.0;
  for (double x : v) t += x;
  return t;
}

std::string f(double v, int prec) {
  if (!std::isfinite(v)) return "-";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", prec, v);
  return b;
}
std::string e(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.1e", v);
  return b;
}

void print_row(const std::string& label, const TrajSetStats& s) {
  char line[300];
  std::snprintf(
      line, sizeof line, "  %-24s %5d  %7s %7s %7s  %8s  %8s  %8s %8s  %4d  %10s\n", label.c_str(),
      s.paths, f(percentile(s.ratios, 0.5), 4).c_str(), f(percentile(s.ratios, 0.95), 4).c_str(),
      f(s.ratios.empty() ? NAN : *std::max_element(s.ratios.begin(), s.ratios.end()), 4).c_str(),
      e(s.max_violation).c_str(), f(s.max_deviation, 4).c_str(),
      f(percentile(s.ms, 0.5), 3).c_str(), f(percentile(s.ms, 0.99), 3).c_str(), s.failures,
      f(sum(s.durations), 2).c_str());
  std::cout << line;
}

/// The reference reproduces the closed forms (straight single-joint path): its largest error (s).
double closed_form_error(const std::vector<BenchPath>& paths, int grid_points) {
  double err = 0.0;
  for (const BenchPath& p : paths) {
    if (p.closed_form < 0.0) continue;
    VecX t(2);
    t << 0.0, 1.0;
    MatX c = MatX::Zero(1, 4);
    c(0, 0) = p.waypoints(0, 0);
    c(0, 1) = p.waypoints(0, 1) - p.waypoints(0, 0);
    const CubicTrajectory line({}, t, c);
    const double T = time_optimal_profile(line, p.limits, {grid_points}).duration;
    err = std::max(err, std::abs(T - p.closed_form));
  }
  return err;
}

/// The reference duration of a result's curve and its change from doubling the grid: the
/// velocity/acceleration reachability analysis, or (with jerk limits) the jerk-limited one.
GridConvergence reference(const TrajBenchSettings& opt, const CubicTrajectory& traj,
                          const TrajectoryLimits& limits, int& unconverged) {
  if (!limits.has_jerk()) return time_optimal_convergence(traj, limits, opt.grid_points);
  GridConvergence g;
  const JerkTimeOptimalResult a = jerk_time_optimal_profile(traj, limits, {opt.jerk_grid_points});
  const JerkTimeOptimalResult b =
      jerk_time_optimal_profile(traj, limits, {2 * opt.jerk_grid_points});
  unconverged += (a.converged ? 0 : 1) + (b.converged ? 0 : 1);
  g.duration = a.duration;
  g.duration_fine = b.duration;
  g.relative_change = std::abs(a.duration - b.duration) / b.duration;
  return g;
}

/// One method on one path, `repeats` times: adds to `s`, or to `res.failures`. Limits with jerk
/// select the jerk-limited reference (closed forms ignore jerk, so they are not used then).
void measure(const TrajBenchSettings& opt, const BenchPath& p, const TrajectoryLimits& limits,
             const std::string& method, const TimeParameterizer& param, int repeats,
             TrajSetStats& s, TrajBenchResult& res) {
  ++s.paths;
  TimingResult r;
  std::vector<double> times;
  std::string error;
  for (int k = 0; k < repeats; ++k) {
    try {
      const auto t0 = std::chrono::steady_clock::now();
      r = param.compute(p.waypoints, limits);
      times.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    } catch (const std::exception& ex) {
      error = ex.what();
      break;
    }
  }
  const bool ok = error.empty() && r.ok() && endpoints_ok(r.trajectory, p.waypoints);
  if (!ok) {
    ++s.failures;
    res.failures.push_back(
        {method, p.set + "/" + p.name, !error.empty() ? error : r.diagnostics.message});
    return;
  }
  const double ms = percentile(times, 0.5);
  s.ms.push_back(ms);
  if (p.set == "random6_raw" && p.waypoints.cols() == 20) s.ms20.push_back(ms);
  const CubicTrajectory& traj = r.trajectory;
  const double T = traj.duration();
  s.durations.push_back(T);
  double ref = 0.0, grid_change = 0.0;
  const int unconverged_before = s.reference_unconverged;
  if (p.closed_form >= 0.0 && !limits.has_jerk()) {
    ref = p.closed_form;
  } else if (traj.num_segments() > 0) {
    const GridConvergence g = reference(opt, traj, limits, s.reference_unconverged);
    ref = g.duration;
    grid_change = g.relative_change;
    s.max_grid_change = std::max(s.max_grid_change, g.relative_change);
  }
  s.ratios.push_back(ref > 0.0 ? T / ref : 1.0);
  if (opt.per_path) {
    std::ostringstream line;
    line << "  " << method << " " << p.set << "/" << p.name << ": ratio " << f(s.ratios.back(), 4)
         << ", T " << f(T, 4) << " s, " << f(ms, 3) << " ms, " << traj.num_knots()
         << " knots, path deviation " << f(r.diagnostics.path_deviation, 4)
         << " rad, reference grid change " << e(grid_change)
         << (s.reference_unconverged > unconverged_before ? " (reference not converged)" : "")
         << " (" << r.diagnostics.message << ")\n";
    res.per_path_lines.push_back(line.str());
  }
  s.max_violation = std::max(s.max_violation, max_limit_violation(traj, limits));
  s.max_deviation = std::max(s.max_deviation, deviation_from_polyline(traj, p.waypoints));
  s.max_path_deviation = std::max(s.max_path_deviation, r.diagnostics.path_deviation);
}

}  // namespace

void TrajSetStats::add(const TrajSetStats& o) {
  paths += o.paths;
  failures += o.failures;
  ratios.insert(ratios.end(), o.ratios.begin(), o.ratios.end());
  ms.insert(ms.end(), o.ms.begin(), o.ms.end());
  ms20.insert(ms20.end(), o.ms20.begin(), o.ms20.end());
  durations.insert(durations.end(), o.durations.begin(), o.durations.end());
  max_violation = std::max(max_violation, o.max_violation);
  max_deviation = std::max(max_deviation, o.max_deviation);
  max_grid_change = std::max(max_grid_change, o.max_grid_change);
  max_path_deviation = std::max(max_path_deviation, o.max_path_deviation);
  reference_unconverged += o.reference_unconverged;
}

TrajBenchResult run_traj_bench(const TrajBenchSettings& opt) {
  std::vector<BenchPath> paths;
  for (const auto& p : opt.paths) {
    auto more = p == "builtin" ? builtin_paths(opt.smoke) : file_paths(p);
    paths.insert(paths.end(), more.begin(), more.end());
  }
  TrajBenchResult res;
  res.paths = paths.size();
  res.methods = time_parameterizer_names();
  std::vector<TimeParameterizerPtr> params;
  for (const auto& m : res.methods) params.push_back(make_time_parameterizer(m));
  res.deviation_tolerance = SplineTimingSettings{}.deviation_tolerance;
  res.repeats = opt.smoke ? 1 : opt.repeats;
  res.closed_form_error = closed_form_error(paths, opt.grid_points);
  for (const auto& p : paths)
    if (std::find(res.sets.begin(), res.sets.end(), p.set) == res.sets.end())
      res.sets.push_back(p.set);
  res.stats.assign(res.methods.size(), std::vector<TrajSetStats>(res.sets.size()));
  // The jerk-limited method once more, with jerk limits, against the jerk-limited reference.
  const JerkLimitedTimeParameterizer jerk;
  res.jerk_per_acceleration = jerk.settings().jerk_per_acceleration;
  if (opt.jerk) res.jerk_stats.assign(res.sets.size(), TrajSetStats{});
  for (const BenchPath& p : paths) {
    const auto si =
        static_cast<size_t>(std::find(res.sets.begin(), res.sets.end(), p.set) - res.sets.begin());
    for (size_t mi = 0; mi < res.methods.size(); ++mi)
      measure(opt, p, p.limits, res.methods[mi], *params[mi], res.repeats, res.stats[mi][si], res);
    if (opt.jerk)
      measure(opt, p, jerk.jerk_limits(p.limits), jerk.name(), jerk, res.repeats,
              res.jerk_stats[si], res);
  }
  return res;
}

void print_traj_bench(const TrajBenchSettings& opt, const TrajBenchResult& res) {
  for (const auto& line : res.per_path_lines) std::cout << line;
  std::cout << "traj-bench: " << res.paths << " paths, " << res.methods.size() << " methods"
            << (opt.smoke ? " (smoke subset)" : "") << "\n"
            << "  reference: reachability (TOPP-RA style) on each result's own curve, "
            << opt.grid_points << " grid points, checked against " << 2 * opt.grid_points
            << "; closed-form paths use the closed form\n"
            << "  reference vs closed forms: max error " << e(res.closed_form_error) << " s\n"
            << "  armkit densification tolerance " << res.deviation_tolerance
            << " rad (vs its raw-waypoint spline); deviation column = distance from the "
               "waypoint polyline (rad)\n"
            << "  seed " << kSeed << ", compute = median of " << res.repeats
            << " runs per path, single thread\n\n";
  const char* header = "  %-24s %5s  %7s %7s %7s  %8s  %8s  %8s %8s  %4s  %10s\n";
  char line[300];
  std::snprintf(line, sizeof line, header, "method / path set", "paths", "r_med", "r_p95", "r_max",
                "max_viol", "dev_rad", "ms_med", "ms_p99", "fail", "sum_T(s)");
  std::cout << line;
  for (size_t mi = 0; mi < res.methods.size(); ++mi) {
    TrajSetStats all;
    for (const auto& s : res.stats[mi]) all.add(s);
    print_row(res.methods[mi], all);
    for (size_t si = 0; si < res.sets.size(); ++si)
      print_row("  " + res.sets[si], res.stats[mi][si]);
    std::cout << "    reference grid change " << opt.grid_points << " vs " << 2 * opt.grid_points
              << " points: max " << e(all.max_grid_change)
              << "; curve moved from its raw spline: max " << f(all.max_path_deviation, 4)
              << " rad\n";
    if (!res.stats[mi].empty() && !all.ms20.empty())
      std::cout << "    median compute for 20-waypoint raw paths: "
                << f(percentile(all.ms20, 0.5), 3) << " ms\n";
  }
  if (!res.jerk_stats.empty()) {
    TrajSetStats all;
    for (const auto& s : res.jerk_stats) all.add(s);
    std::cout << "\n  jerk-limited (jerk limit = " << res.jerk_per_acceleration
              << " x acceleration limit), against the jerk-limited reference on each result's "
                 "own curve ("
              << opt.jerk_grid_points << " grid points, checked against "
              << 2 * opt.jerk_grid_points << ")\n";
    print_row("armkit_jerk", all);
    for (size_t si = 0; si < res.sets.size(); ++si)
      print_row("  " + res.sets[si], res.jerk_stats[si]);
    std::cout << "    reference grid change: max " << e(all.max_grid_change) << "; references "
              << "not converged: " << all.reference_unconverged << " of " << 2 * all.paths << "\n";
    if (!all.ms20.empty())
      std::cout << "    compute for 20-waypoint raw paths: median "
                << f(percentile(all.ms20, 0.5), 3) << " ms, p99 "
                << f(percentile(all.ms20, 0.99), 3) << " ms\n";
  }
  if (!res.failures.empty()) {
    std::cout << "\n  failures:\n";
    for (const auto& fl : res.failures)
      std::cout << "    " << fl.method << " " << fl.path << ": " << fl.reason << "\n";
  }
}

std::string traj_bench_json(const TrajBenchSettings& opt, const TrajBenchResult& res) {
  json results = json::array();
  for (size_t mi = 0; mi < res.methods.size(); ++mi) {
    TrajSetStats all;
    for (const auto& s : res.stats[mi]) all.add(s);
    json row = stats_json(all, res.methods[mi]);
    json by = json::object();
    for (size_t si = 0; si < res.sets.size(); ++si)
      by[res.sets[si]] = stats_json(res.stats[mi][si], res.methods[mi]);
    row["by_path_set"] = by;
    results.push_back(row);
  }
  json failures = json::array();
  for (const auto& fl : res.failures)
    failures.push_back({{"method", fl.method}, {"path", fl.path}, {"reason", fl.reason}});
  json out;
  out["results"] = results;
  if (!res.jerk_stats.empty()) {
    TrajSetStats all;
    for (const auto& s : res.jerk_stats) all.add(s);
    json row = stats_json(all, "armkit_jerk");
    json by = json::object();
    for (size_t si = 0; si < res.sets.size(); ++si)
      by[res.sets[si]] = stats_json(res.jerk_stats[si], "armkit_jerk");
    row["by_path_set"] = by;
    row["jerk_per_acceleration"] = res.jerk_per_acceleration;
    row["reference"] = "jerk-limited interior point on each result's own curve";
    row["reference_grid_points"] = opt.jerk_grid_points;
    out["jerk_results"] = json::array({row});
  }
  out["failures"] = failures;
  out["settings"] = {{"deviation_tolerance_rad", res.deviation_tolerance},
                     {"deviation_measure",
                      "Euclidean joint-space distance from the waypoint "
                      "polyline, 2000 samples per trajectory"},
                     {"reference", "reachability (TOPP-RA style) on each result's own curve"},
                     {"grid_points", opt.grid_points},
                     {"reference_closed_form_max_error_s", res.closed_form_error},
                     {"dense_path_step_rad", kDenseStep},
                     {"seed", kSeed},
                     {"repeats", res.repeats},
                     {"smoke", opt.smoke},
                     {"hardware_threads", std::thread::hardware_concurrency()},
                     {"jerk_limits", false},
                     {"jerk_section", opt.jerk}};
  return out.dump(2) + "\n";
}

}  // namespace armkit::bench
