// The execution for the page: the report's summary and place errors, and the log's curves.

#include <charconv>
#include <cmath>

#include "armkit/core/error.hpp"
#include "json.hpp"
#include "view_detail.hpp"

namespace armkit::view_detail {
namespace {

using nlohmann::json;

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::size_t from = 0;
  for (;;) {
    const std::size_t comma = line.find(',', from);
    out.push_back(line.substr(from, comma == std::string::npos ? std::string::npos : comma - from));
    if (comma == std::string::npos) return out;
    from = comma + 1;
  }
}

double number(const std::string& text, const SourceLocation& where, const std::string& column) {
  double v = 0.0;
  const char* end = text.data() + text.size();
  const auto [p, ec] = std::from_chars(text.data(), end, v);
  if (ec != std::errc() || p != end || !std::isfinite(v))
    throw ParseError(where, column + ": expected a finite number, got '" + text + "'");
  return v;
}

// The log's columns: t, phase, then ref_, meas_, actual_, cmd_ per joint, then ee_error_mm.
json log_json(const std::string& text, const std::string& source,
              const std::vector<std::string>& joints, std::size_t max_rows) {
  std::vector<std::string> lines;
  for (std::size_t from = 0; from < text.size();) {
    std::size_t nl = text.find('\n', from);
    if (nl == std::string::npos) nl = text.size();
    std::string line = text.substr(from, nl - from);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(std::move(line));
    from = nl + 1;
  }
  std::string expected = "t,phase";
  for (const auto& j : joints)
    expected += ",ref_" + j + ",meas_" + j + ",actual_" + j + ",cmd_" + j;
  expected += ",ee_error_mm";
  if (lines.empty() || lines.front() != expected)
    throw ParseError({source, 1, 0},
                     "expected the header of `armkit execute --log` for the plan's "
                     "joints: " +
                         expected);
  const std::size_t rows = lines.size() - 1, n = joints.size();
  const std::size_t stride =
      std::max<std::size_t>(1, (rows + max_rows - 1) / std::max<std::size_t>(max_rows, 1));
  const std::vector<std::string> names = split(expected);
  std::vector<float> t;
  std::vector<std::vector<float>> ref(n), actual(n), error(n);
  std::vector<float> ee;
  for (std::size_t r = 1; r < lines.size(); ++r) {
    if (lines[r].empty()) continue;
    const SourceLocation where{source, static_cast<int>(r + 1), 0};
    const auto cells = split(lines[r]);
    if (cells.size() != names.size())
      throw ParseError(where, "expected " + std::to_string(names.size()) + " columns, got " +
                                  std::to_string(cells.size()));
    if ((r - 1) % stride != 0) continue;
    t.push_back(static_cast<float>(number(cells[0], where, "t")));
    for (std::size_t j = 0; j < n; ++j) {
      const double a = number(cells[2 + 4 * j], where, names[2 + 4 * j]);
      const double b = number(cells[4 + 4 * j], where, names[4 + 4 * j]);
      ref[j].push_back(static_cast<float>(a));
      actual[j].push_back(static_cast<float>(b));
      error[j].push_back(static_cast<float>(a - b));
    }
    ee.push_back(static_cast<float>(number(cells.back(), where, "ee_error_mm")));
  }
  auto rows_f32 = [](const std::vector<std::vector<float>>& v) {
    std::vector<float> all;
    for (const auto& row : v) all.insert(all.end(), row.begin(), row.end());
    return pack_f32(all);
  };
  return {{"count", t.size()},
          {"t_f32", pack_f32(t)},
          {"ref_f32", rows_f32(ref)},
          {"actual_f32", rows_f32(actual)},
          {"error_f32", rows_f32(error)},
          {"ee_error_mm_f32", pack_f32(ee)}};
}

json report_json(const ViewExecution& e, const std::vector<std::string>& joints,
                 std::size_t max_rows) {
  const json r = detail::parse_json(e.report_json, e.report_source);
  const SourceLocation where{e.report_source, 0, 0};
  if (!r.is_object() || r.value("format", "") != "armkit_execution")
    throw ParseError(where,
                     "format: expected \"armkit_execution\" (a report of `armkit execute "
                     "--json`)");
  json out{{"completed", r.value("completed", false)},
           {"fault", r.value("fault", "")},
           {"duration_s", r.value("duration_s", 0.0)},
           {"ee_rms_mm", r.value("ee_rms_mm", 0.0)},
           {"ee_max_mm", r.value("ee_max_mm", 0.0)},
           {"errors_measured_on", r.value("errors_measured_on", "")}};
  json places = json::array();
  if (r.contains("places")) {
    if (!r["places"].is_array()) throw ParseError(where, "places: expected an array");
    for (const auto& p : r["places"]) {
      if (!p.is_object() || !p.contains("time_s") || !p["time_s"].is_number() ||
          !p.contains("error_mm") || !p["error_mm"].is_number())
        throw ParseError(where, "places: each entry needs the numbers time_s and error_mm");
      places.push_back({{"object", p.value("object", "")},
                        {"time_s", p["time_s"].get<double>()},
                        {"error_mm", p["error_mm"].get<double>()}});
    }
  }
  out["places"] = std::move(places);
  json per_joint = json::array();
  if (r.contains("joints") && r["joints"].is_array())
    for (const auto& j : r["joints"])
      if (j.is_object())
        per_joint.push_back({{"joint", j.value("joint", "")},
                             {"rms_error_deg", j.value("rms_error_deg", 0.0)},
                             {"max_error_deg", j.value("max_error_deg", 0.0)}});
  out["joints"] = std::move(per_joint);
  if (!e.log_csv.empty()) out["log"] = log_json(e.log_csv, e.log_source, joints, max_rows);
  return out;
}

}  // namespace

json execution_json(const ViewExecution& e, const std::vector<std::string>& joints,
                    std::size_t max_rows) {
  try {
    return report_json(e, joints, max_rows);
  } catch (const json::exception& x) {  // a field of another type
    throw ParseError({e.report_source, 0, 0}, std::string("unexpected content: ") + x.what());
  }
}

}  // namespace armkit::view_detail
