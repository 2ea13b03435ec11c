// SRDF (MoveIt's semantic robot description): groups, group states and disabled collision pairs,
// read with tinyxml2 so that every error names the file and line.

#include "armkit/model/srdf.hpp"
#include "xml_util.hpp"

#include <tinyxml2.h>

#include <cmath>
#include <cstdlib>

#include "load_util.hpp"

namespace armkit {

namespace {

using tinyxml2::XMLElement;

int line_of(const XMLElement* e) {
  return e ? e->GetLineNum() : 0;
}

/// The value of `attr`, which must be present and non-empty.
std::string required(const std::string& file, const XMLElement* e, const char* attr,
                     const std::string& owner) {
  const char* v = e->Attribute(attr);
  if (v == nullptr)
    throw ParseError({file, line_of(e)},
                     owner + ": <" + e->Name() + "> is missing the attribute '" + attr + "'");
  if (*v == '\0')
    throw ParseError({file, line_of(e)},
                     owner + ": <" + e->Name() + "> has an empty attribute '" + attr + "'");
  return v;
}

std::string ignored(const std::string& file, const XMLElement* e, const std::string& inside = {}) {
  std::string s = SourceLocation{file, line_of(e), 0}.str() + ": <" + e->Name() + ">";
  if (!inside.empty()) s += " inside " + inside;
  return s + " ignored";
}

SrdfGroup read_group(const std::string& file, const XMLElement* g, std::vector<std::string>& ign) {
  SrdfGroup group;
  group.name = required(file, g, "name", "<group>");
  group.where = {file, line_of(g), 0};
  const std::string owner = "group '" + group.name + "'";
  for (const XMLElement* c = g->FirstChildElement(); c; c = c->NextSiblingElement()) {
    const std::string tag = c->Name();
    if (tag == "chain")
      group.chains.push_back(
          {required(file, c, "base_link", owner), required(file, c, "tip_link", owner)});
    else if (tag == "joint")
      group.joints.push_back(required(file, c, "name", owner));
    else if (tag == "link")
      group.links.push_back(required(file, c, "name", owner));
    else if (tag == "group")
      group.subgroups.push_back(required(file, c, "name", owner));
    else
      ign.push_back(ignored(file, c, owner));
  }
  return group;
}

SrdfGroupState read_group_state(const std::string& file, const XMLElement* s,
                                std::vector<std::string>& ign) {
  SrdfGroupState state;
  state.name = required(file, s, "name", "<group_state>");
  state.group = required(file, s, "group", "group_state '" + state.name + "'");
  state.where = {file, line_of(s), 0};
  const std::string owner = "group_state '" + state.name + "'";
  for (const XMLElement* c = s->FirstChildElement(); c; c = c->NextSiblingElement()) {
    if (std::string(c->Name()) != "joint") {
      ign.push_back(ignored(file, c, owner));
      continue;
    }
    const std::string joint = required(file, c, "name", owner);
    const std::string text = required(file, c, "value", owner + ", joint '" + joint + "'");
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    while (end && (*end == ' ' || *end == '\t')) ++end;
    if (end == text.c_str() || *end != '\0' || !std::isfinite(v))
      throw ParseError(
          {file, line_of(c)},
          owner + ", joint '" + joint + "': value: expected a finite number, found '" + text + "'");
    state.values[joint] = v;
  }
  return state;
}

}  // namespace

const SrdfGroup* Srdf::find_group(const std::string& name) const {
  for (const auto& g : groups)
    if (g.name == name) return &g;
  return nullptr;
}

Srdf load_srdf_string(const std::string& xml, const std::string& source_name) {
  const std::string& file = source_name;
  tinyxml2::XMLDocument doc;
  xml::parse(doc, xml, file);
  const XMLElement* robot = doc.RootElement();
  if (robot == nullptr || std::string(robot->Name()) != "robot")
    throw ParseError({file, line_of(robot)}, "expected <robot> as the root element, found <" +
                                                 std::string(robot ? robot->Name() : "nothing") +
                                                 ">");
  Srdf srdf;
  srdf.source_file = file;
  if (const char* name = robot->Attribute("name")) srdf.robot_name = name;
  for (const XMLElement* e = robot->FirstChildElement(); e; e = e->NextSiblingElement()) {
    const std::string tag = e->Name();
    if (tag == "group") {
      srdf.groups.push_back(read_group(file, e, srdf.ignored));
    } else if (tag == "group_state") {
      srdf.group_states.push_back(read_group_state(file, e, srdf.ignored));
    } else if (tag == "disable_collisions") {
      SrdfDisabledPair p;
      p.link1 = required(file, e, "link1", "<disable_collisions>");
      p.link2 = required(file, e, "link2", "<disable_collisions>");
      if (const char* r = e->Attribute("reason")) p.reason = r;
      p.where = {file, line_of(e), 0};
      srdf.disabled_collisions.push_back(std::move(p));
    } else {
      srdf.ignored.push_back(ignored(file, e));
    }
  }
  return srdf;
}

Srdf load_srdf(const std::filesystem::path& file) {
  return load_srdf_string(detail::read_file(file), file.string());
}

}  // namespace armkit
