// The page: data and script inlined into one HTML file; the script found where armkit put it.

#include "armkit/view/view.hpp"

#include <cctype>
#include <cstdlib>

#include "armkit/core/error.hpp"
#include "armkit/core/paths.hpp"
#include "armkit/core/text.hpp"
#include "file.hpp"

namespace armkit {
namespace {

namespace fs = std::filesystem;

// JSON text inside <script>: "</" could end the element early; "<\\/" means the same in JSON.
std::string json_safe(std::string text) {
  for (std::size_t at = text.find("</"); at != std::string::npos; at = text.find("</", at + 3))
    text.replace(at, 2, "<\\/");
  return text;
}

// Script text inside <script>: only "</script" ends it (the bundler escapes it in strings; a
// bundle that still has one is refused rather than broken).
const std::string& script_checked(const std::string& script) {
  for (std::size_t at = script.find("</"); at != std::string::npos;
       at = script.find("</", at + 2)) {
    std::string tag = script.substr(at + 2, 6);
    for (char& ch : tag) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    if (tag == "script")
      throw InvalidArgument("page_html: the script contains \"</script\"; it cannot be inlined");
  }
  return script;
}

}  // namespace

std::string viewer_script() {
  if (const char* env = std::getenv("ARMKIT_VIEW_SCRIPT"); env && *env) {
    std::error_code ec;
    if (!fs::is_regular_file(env, ec))
      throw FileError(std::string(env) + " (ARMKIT_VIEW_SCRIPT): no viewer script there");
    return detail::read_file(env);
  }
  std::error_code ec;
  const fs::path built = ARMKIT_VIEW_SCRIPT_BUILT;
  if (fs::is_regular_file(built, ec)) return detail::read_file(built);
  const fs::path installed = data_dir() / "web" / "armkit-view.js";
  if (fs::is_regular_file(installed, ec)) return detail::read_file(installed);
  const std::string missing = ARMKIT_VIEW_MISSING;
  throw FileError("the viewer's script is not built (" +
                  (missing.empty() ? built.string() + " is missing; rebuild armkit" : missing) +
                  "); install node and npm, run `npm ci` in web/, then configure and build armkit "
                  "again");
}

std::string page_html(const std::string& title, const std::string& data_json,
                      const std::string& script) {
  std::string page;
  page.reserve(data_json.size() + script.size() + 512);
  page +=
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
      "<title>";
  page += xml_escape(title);
  page += "</title>\n</head>\n<body>\n<script type=\"application/json\" id=\"armkit-data\">";
  page += json_safe(data_json);
  page += "</script>\n<script>\n";
  page += script_checked(script);
  page += "\n</script>\n</body>\n</html>\n";
  return page;
}

std::string plan_view_html(const Plan& plan, const ViewExecution* execution,
                           const ViewSettings& settings, std::string* notes) {
  const std::string script = viewer_script();  // before the work: say early what is missing
  const std::string title =
      "armkit view: " + (plan.scenario_name.empty() ? plan.robot_name : plan.scenario_name);
  return page_html(title, view_data_json(plan, execution, settings, notes), script);
}

}  // namespace armkit
