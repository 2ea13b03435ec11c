#include "armkit/trajectory/trajectory_io.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "armkit/core/error.hpp"
#include "file.hpp"
#include "json.hpp"

namespace armkit {

using nlohmann::json;

namespace {

json vec(const VecX& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

std::vector<std::string> names_of(const CubicTrajectory& t) {
  if (!t.joint_names().empty()) return t.joint_names();
  std::vector<std::string> n;
  for (int j = 0; j < t.dof(); ++j) n.push_back("joint_" + std::to_string(j + 1));
  return n;
}

std::string g17(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

}  // namespace

std::string to_trajectory_json(const CubicTrajectory& t, const TrajectoryLimits& limits) {
  json j;
  j["format"] = "armkit_trajectory";
  j["version"] = 1;
  j["joint_names"] = names_of(t);
  j["duration"] = t.duration();
  json lim;
  lim["velocity"] = vec(limits.velocity);
  lim["acceleration"] = vec(limits.acceleration);
  lim["jerk"] = limits.has_jerk() ? vec(limits.jerk) : json(nullptr);
  j["limits"] = lim;
  json knots = json::array();
  for (int k = 0; k < t.num_knots(); ++k)
    knots.push_back({{"time_from_start", t.knot_times()[k]},
                     {"positions", vec(t.knot_position(k))},
                     {"velocities", vec(t.knot_velocity(k))},
                     {"accelerations", vec(t.knot_acceleration(k))}});
  j["knots"] = knots;
  json segs = json::array();
  for (int k = 0; k < t.num_segments(); ++k) {
    json c = json::array();
    for (int r = 0; r < t.dof(); ++r)
      c.push_back({t.coefficients()(r, 4 * k), t.coefficients()(r, 4 * k + 1),
                   t.coefficients()(r, 4 * k + 2), t.coefficients()(r, 4 * k + 3)});
    segs.push_back({{"start", t.knot_times()[k]},
                    {"duration", t.knot_times()[k + 1] - t.knot_times()[k]},
                    {"coefficients", c}});
  }
  j["segments"] = segs;
  j["coefficient_convention"] = "theta(tau) = a0 + a1*tau + a2*tau^2 + a3*tau^3, tau = t - start";
  return j.dump(1) + "\n";
}

TrajectoryFile trajectory_from_json(const std::string& text, const std::string& source_name) {
  const json j = detail::parse_json(text, source_name);
  // Where the content being read is: errors name its line.
  std::vector<detail::JsonStep> at;
  auto fail = [&](const std::string& what) -> ParseError {
    return ParseError({source_name, detail::json_line(text, at), 0}, what);
  };
  try {
    if (!j.is_object() || j.value("format", "") != "armkit_trajectory")
      throw fail("expected an object with \"format\": \"armkit_trajectory\"");
    if (j.value("version", 0) != 1)
      throw fail("unsupported version " + j.value("version", json(0)).dump() + " (expected 1)");
    at = {"joint_names"};
    const auto names = j.at("joint_names").get<std::vector<std::string>>();
    const int dof = static_cast<int>(names.size());
    auto to_vec = [&](const json& a, const std::string& what) {
      const auto v = a.get<std::vector<double>>();
      if (static_cast<int>(v.size()) != dof)
        throw fail(what + ": expected " + std::to_string(dof) + " values, found " +
                   std::to_string(v.size()));
      return VecX(Eigen::Map<const VecX>(v.data(), dof));
    };
    TrajectoryFile out;
    at = {"limits"};
    const json& lim = j.at("limits");
    out.limits.joint_names = names;
    if (!lim.at("velocity").empty())
      out.limits.velocity = to_vec(lim.at("velocity"), "limits.velocity");
    if (!lim.at("acceleration").empty())
      out.limits.acceleration = to_vec(lim.at("acceleration"), "limits.acceleration");
    if (lim.contains("jerk") && !lim.at("jerk").is_null())
      out.limits.jerk = to_vec(lim.at("jerk"), "limits.jerk");
    at = {"knots"};
    const json& knots = j.at("knots");
    at = {"segments"};
    const json& segs = j.at("segments");
    at = {"knots"};
    if (knots.empty()) throw fail("expected at least one knot");
    if (segs.size() + 1 != knots.size())
      throw fail("expected " + std::to_string(knots.size() - 1) + " segments for " +
                 std::to_string(knots.size()) + " knots, found " + std::to_string(segs.size()));
    VecX times(static_cast<Eigen::Index>(knots.size()));
    for (std::size_t k = 0; k < knots.size(); ++k) {
      at = {"knots", k};
      times[static_cast<Eigen::Index>(k)] = knots[k].at("time_from_start").get<double>();
    }
    MatX c(dof, 4 * static_cast<Eigen::Index>(segs.size()));
    for (std::size_t k = 0; k < segs.size(); ++k) {
      at = {"segments", k};
      const json& rows = segs[k].at("coefficients");
      if (static_cast<int>(rows.size()) != dof)
        throw fail("segment " + std::to_string(k) + ": expected " + std::to_string(dof) +
                   " coefficient rows, found " + std::to_string(rows.size()));
      for (int r = 0; r < dof; ++r) {
        const auto a = rows[static_cast<std::size_t>(r)].get<std::vector<double>>();
        if (a.size() != 4)
          throw fail("segment " + std::to_string(k) + ", joint " + std::to_string(r) +
                     ": expected 4 coefficients, found " + std::to_string(a.size()));
        for (int p = 0; p < 4; ++p)
          c(r, 4 * static_cast<Eigen::Index>(k) + p) = a[static_cast<std::size_t>(p)];
      }
    }
    at = {"segments"};
    if (!c.allFinite()) throw fail("the segments' coefficients must be finite numbers");
    // The knots and durations repeat what the coefficients say; a file where they disagree has
    // been edited or damaged, and which of the two to trust cannot be known.
    const std::size_t nseg = segs.size();
    auto num = [](double v) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.9g", v);
      return std::string(buf);
    };
    auto same_span = [](double d, double span) {
      return std::abs(d - span) <= 1e-9 * std::max(1.0, std::abs(span));
    };
    VecX hold;
    for (std::size_t k = 0; k < knots.size(); ++k) {
      const std::string what = "knot " + std::to_string(k);
      at = {"knots", k};
      const VecX p = to_vec(knots[k].at("positions"), what + " positions");
      if (!p.allFinite()) throw fail(what + " positions: expected finite numbers");
      if (k == 0) hold = p;
      auto agree = [&](const VecX& from_coefficients, const char* end) {
        for (int r = 0; r < dof; ++r)
          if (std::abs(p[r] - from_coefficients[r]) > 1e-6 * std::max(1.0, std::abs(p[r])))
            throw fail(what + " positions: joint '" + names[static_cast<std::size_t>(r)] +
                       "' is at " + num(p[r]) + ", the " + end + " " + num(from_coefficients[r]));
      };
      const auto kk = static_cast<Eigen::Index>(k);
      if (k < nseg) agree(c.col(4 * kk), "coefficients of the segment starting there put it at");
      if (k >= 1) {
        const double d = times[kk] - times[kk - 1];
        const VecX end = c.col(4 * (kk - 1)) + d * c.col(4 * (kk - 1) + 1) +
                         d * d * c.col(4 * (kk - 1) + 2) + d * d * d * c.col(4 * (kk - 1) + 3);
        agree(end, "coefficients of the segment ending there put it at");
      }
    }
    for (std::size_t k = 0; k < nseg; ++k)
      if (segs[k].contains("duration")) {
        at = {"segments", k, "duration"};
        const auto kk = static_cast<Eigen::Index>(k);
        const double d = segs[k].at("duration").get<double>(), span = times[kk + 1] - times[kk];
        if (!same_span(d, span))
          throw fail("segment " + std::to_string(k) + ": duration " + num(d) +
                     " s, but its knots are " + num(span) + " s apart");
      }
    if (j.contains("duration")) {
      at = {"duration"};
      const double d = j.at("duration").get<double>();
      const double span = times[times.size() - 1] - times[0];
      if (!same_span(d, span))
        throw fail("duration " + num(d) + " s, but the knots span " + num(span) + " s");
    }
    out.trajectory = CubicTrajectory(names, times, c, segs.empty() ? hold : VecX());
    return out;
  } catch (const json::exception& e) {
    throw fail(std::string("invalid trajectory: ") + e.what());
  } catch (const InvalidArgument& e) {
    throw fail(e.what());
  }
}

void write_trajectory_json(const std::filesystem::path& file, const CubicTrajectory& trajectory,
                           const TrajectoryLimits& limits) {
  detail::write_file(file, to_trajectory_json(trajectory, limits));
}

TrajectoryFile read_trajectory_json(const std::filesystem::path& file) {
  return trajectory_from_json(detail::read_file(file), file.string());
}

std::string to_joint_trajectory_yaml(const CubicTrajectory& t) {
  std::ostringstream y;
  auto list = [&](const VecX& v) {
    y << "[";
    for (Eigen::Index i = 0; i < v.size(); ++i) y << (i ? ", " : "") << g17(v[i]);
    y << "]";
  };
  y << "header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: ''\njoint_names:\n";
  for (const auto& n : names_of(t)) y << "- " << n << "\n";
  y << "points:\n";
  for (int k = 0; k < t.num_knots(); ++k) {
    const double tk = t.knot_times()[k];
    long long ns = std::llround(tk * 1e9);
    y << "- positions: ";
    list(t.knot_position(k));
    y << "\n  velocities: ";
    list(t.knot_velocity(k));
    y << "\n  accelerations: ";
    list(t.knot_acceleration(k));
    y << "\n  effort: []\n  time_from_start:\n    sec: " << ns / 1000000000LL
      << "\n    nanosec: " << ns % 1000000000LL << "\n";
  }
  return y.str();
}

std::string to_trajectory_csv(const CubicTrajectory& t, double rate_hz) {
  if (!(rate_hz >= 0.0) || !std::isfinite(rate_hz))
    throw InvalidArgument("to_trajectory_csv: expected a rate >= 0 Hz (0 = knots), found " +
                          std::to_string(rate_hz));
  const auto names = names_of(t);
  std::ostringstream c;
  c << "time";
  for (const char* kind : {"pos", "vel", "acc"})
    for (const auto& n : names) c << "," << n << "_" << kind;
  c << "\n";
  auto row = [&](double time, const VecX& q, const VecX& v, const VecX& a) {
    c << g17(time);
    for (const VecX* x : {&q, &v, &a})
      for (Eigen::Index i = 0; i < x->size(); ++i) c << "," << g17((*x)[i]);
    c << "\n";
  };
  if (rate_hz == 0.0) {
    for (int k = 0; k < t.num_knots(); ++k)
      row(t.knot_times()[k], t.knot_position(k), t.knot_velocity(k), t.knot_acceleration(k));
  } else {
    const SampledTrajectory s = t.sample(rate_hz);
    for (Eigen::Index i = 0; i < s.time.size(); ++i)
      row(s.time[i], s.position.col(i), s.velocity.col(i), s.acceleration.col(i));
  }
  return c.str();
}

}  // namespace armkit
