#pragma once
/// @file
/// The viewer: a plan (and optionally an execution of it) as one self-contained HTML page that
/// opens from `file://` with no network. The page shows the robot from its visual meshes (packed
/// as quantised, base64-encoded arrays, decimated to a triangle budget), the scene, the objects
/// picked and carried from each grasp to each place, the tool path, the collision spheres, and
/// plots of the joints against their limits (and, with an execution, the reference against the
/// measured angles and the tracking error). Every link pose is computed here with armkit's forward
/// kinematics and embedded frame by frame, so the page parses no robot file.
///
/// The page's script (three.js, uPlot and armkit's own code, bundled from `web/` when armkit is
/// built with node) is read from the build or install folder; `viewer_script` says what is
/// missing when it is not there. The same script draws `page_html`'s figures (control-bench).

#include <filesystem>
#include <string>

#include "armkit/plan/plan.hpp"

namespace armkit {

/// How a plan is turned into a page.
struct ViewSettings {
  double frame_rate_hz = 30.0;  ///< link poses sampled per second of motion (1/s), > 0
  /// The visual meshes (robot and scene) together are decimated to about this many triangles,
  /// each in proportion to its own count, when they have more: a software renderer (a headless
  /// browser) then still redraws a frame in tens of milliseconds.
  int triangle_budget = 20000;
  /// Collision spheres shown per geometry: the sphere tree cut where a node's radius falls below
  /// this fraction of the geometry's bounding radius (dimensionless, in (0, 1]).
  double sphere_fraction = 0.3;
  /// The scenario the plan was made from (the scene and the objects); empty: the plan's
  /// scenario file, as written, beside the plan file, or in armkit's data folder (a shipped
  /// scenario). Without one the page shows the robot only.
  std::filesystem::path scenario_file;
};

/// An execution of the plan: the report of `armkit execute --json` and the CSV of `--log`.
struct ViewExecution {
  std::string report_json;    ///< the report's text ("armkit_execution" version 1)
  std::string report_source;  ///< its file name, for messages
  std::string log_csv;        ///< the log's text (empty: no log)
  std::string log_source;     ///< its file name, for messages
};

/// The page's data as JSON text ("armkit_view" version 1): robot meshes and link poses per frame,
/// scene, objects, tool path, spheres, joint samples and limits, and the execution when given.
/// `notes` receives what was left out and why (e.g. the scenario file was not found).
/// @throws FileError when the robot file or a mesh cannot be read; ParseError for a report or
/// log that is not what `armkit execute` writes (source:line, the field); InvalidArgument for
/// settings out of range or a plan whose joints the robot does not have.
std::string view_data_json(const Plan& plan, const ViewExecution* execution,
                           const ViewSettings& settings, std::string* notes = nullptr);

/// The viewer's bundled script (JavaScript text).
/// @throws FileError naming what is missing (node, npm, or `npm ci` in web/) when armkit was built
/// without it, or the file when it cannot be read.
std::string viewer_script();

/// One self-contained HTML page titled `title` with `data_json` (the data of `view_data_json`, or
/// a figures page: `{"format": "armkit_figures", ...}`, see docs/viewer.md) and `script` inlined.
std::string page_html(const std::string& title, const std::string& data_json,
                      const std::string& script);

/// `page_html` of `view_data_json` with `viewer_script()`: the whole page of a plan.
std::string plan_view_html(const Plan& plan, const ViewExecution* execution,
                           const ViewSettings& settings = {}, std::string* notes = nullptr);

}  // namespace armkit
