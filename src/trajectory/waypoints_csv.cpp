// Joint-space waypoints from CSV (see waypoints_csv.hpp).

#include "armkit/trajectory/waypoints_csv.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "armkit/core/error.hpp"
#include "armkit/trajectory/time_parameterization.hpp"
#include "number.hpp"

namespace armkit {
namespace {

using detail::num_text;

constexpr std::size_t kMaxWaypoints = 1000000;
constexpr std::size_t kMaxColumns = 64;

// `cell` (spaces around it ignored) as a whole number; nullopt when any of it is not a number.
std::optional<double> csv_number(const std::string& cell) {
  const auto first = cell.find_first_not_of(" \t\r");
  if (first == std::string::npos) return std::nullopt;
  const auto last = cell.find_last_not_of(" \t\r");
  const std::string t = cell.substr(first, last - first + 1);
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  if (end != t.c_str() + t.size()) return std::nullopt;
  return v;
}

}  // namespace

// Waypoints from CSV: one waypoint per line, comma-separated numbers, every cell a whole finite
// number; a first line of names only (no cell a number) is taken as joint names.
WaypointTable read_waypoints_csv(const std::string& file) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec))
    throw FileError(file + ": cannot read (it is a directory)");
  std::ifstream in(file);
  if (!in) throw FileError(file + ": cannot open");
  WaypointTable w;
  std::vector<std::vector<double>> rows;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (cells.size() > kMaxColumns)
      throw ParseError({file, lineno, 0}, "more than " + std::to_string(kMaxColumns) + " values");
    std::vector<double> row;
    std::size_t numbers = 0;
    for (const auto& c : cells)
      if (const auto v = csv_number(c)) {
        row.push_back(*v);
        ++numbers;
      }
    if (numbers == 0 && rows.empty() && w.names.empty()) {
      w.names = cells;
      continue;
    }
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const auto v = csv_number(cells[i]);
      if (!v)
        throw ParseError({file, lineno, 0}, "value " + std::to_string(i + 1) +
                                                ": expected a number, found '" + cells[i] + "'");
      if (!std::isfinite(*v))
        throw ParseError({file, lineno, 0}, "value " + std::to_string(i + 1) +
                                                ": expected a finite number, found '" + cells[i] +
                                                "'");
    }
    if (!rows.empty() && row.size() != rows[0].size())
      throw ParseError({file, lineno, 0}, "expected " + std::to_string(rows[0].size()) +
                                              " values, found " + std::to_string(row.size()));
    if (rows.size() == kMaxWaypoints)
      throw ParseError({file, lineno, 0},
                       "more than " + std::to_string(kMaxWaypoints) + " waypoints");
    rows.push_back(row);
    w.lines.push_back(lineno);
  }
  if (rows.empty()) throw ParseError({file, lineno, 0}, "no waypoints");
  w.positions.resize(static_cast<Eigen::Index>(rows[0].size()),
                     static_cast<Eigen::Index>(rows.size()));
  for (size_t c = 0; c < rows.size(); ++c)
    for (size_t r = 0; r < rows[c].size(); ++r)
      w.positions(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = rows[c][r];
  return w;
}

// Every waypoint has one value per joint of `chain`, within the joint's limits.
// @throws ParseError at the waypoint's line.
void check_waypoints(const std::string& file, const WaypointTable& w, const KinematicChain& chain) {
  const std::vector<std::string> names = limits_from_chain(chain).joint_names;
  if (w.positions.rows() != chain.dof())
    throw ParseError({file, w.lines.front(), 0}, "expected " + std::to_string(chain.dof()) +
                                                     " values (one per joint), found " +
                                                     std::to_string(w.positions.rows()));
  constexpr double kTolerance = 1e-9;  // rad or m: a limit written out and read back
  for (Eigen::Index c = 0; c < w.positions.cols(); ++c)
    for (Eigen::Index j = 0; j < w.positions.rows(); ++j) {
      const double v = w.positions(j, c), lo = chain.lower()[j], hi = chain.upper()[j];
      if (v < lo - kTolerance || v > hi + kTolerance)
        throw ParseError({file, w.lines[static_cast<size_t>(c)], 0},
                         "joint '" + names[static_cast<size_t>(j)] + "' at " + num_text(v) +
                             " is outside its limits [" + num_text(lo) + ", " + num_text(hi) + "]");
    }
}

}  // namespace armkit
