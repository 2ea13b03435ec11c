// SRDF (MoveIt's semantic robot description): groups, group states and disabled collision pairs,
// read with tinyxml2 so that every error names the file and line.

#include "armkit/model/srdf.hpp"
#include "xml_util.hpp"

#include <tinyxml2.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "armkit/model/robot_model.hpp"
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
    const SourceLocation at{file, line_of(c), 0};
    if (tag == "chain") {
      group.chains.push_back(
          {required(file, c, "base_link", owner), required(file, c, "tip_link", owner), at});
    } else if (tag == "joint") {
      group.joints.push_back(required(file, c, "name", owner));
      group.joints_where.push_back(at);
    } else if (tag == "link") {
      group.links.push_back(required(file, c, "name", owner));
      group.links_where.push_back(at);
    } else if (tag == "group") {
      group.subgroups.push_back(required(file, c, "name", owner));
      group.subgroups_where.push_back(at);
    } else {
      ign.push_back(ignored(file, c, owner));
    }
  }
  if (group.chains.empty() && group.joints.empty() && group.links.empty() &&
      group.subgroups.empty())
    throw ParseError(group.where, owner +
                                      " is empty: expected at least one <chain>, <joint>, <link> "
                                      "or <group> inside it");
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
    state.values_where[joint] = {file, line_of(c), 0};
  }
  return state;
}

/// `where[i]`, or `fallback` for an SRDF built in code without element locations.
const SourceLocation& location(const std::vector<SourceLocation>& where, size_t i,
                               const SourceLocation& fallback) {
  return i < where.size() ? where[i] : fallback;
}

std::string group_list(const Srdf& srdf) {
  std::string list;
  for (const auto& g : srdf.groups) list += (list.empty() ? "" : ", ") + g.name;
  return list.empty() ? "none" : list;
}

/// Checks that need all groups: unique names, subgroups and group_state groups that exist.
void check_group_names(const Srdf& srdf) {
  for (size_t i = 0; i < srdf.groups.size(); ++i)
    for (size_t k = 0; k < i; ++k)
      if (srdf.groups[k].name == srdf.groups[i].name)
        throw ParseError(srdf.groups[i].where,
                         "group '" + srdf.groups[i].name + "' is defined twice (first at " +
                             srdf.groups[k].where.str() + "): expected unique group names");
  for (const auto& g : srdf.groups)
    for (size_t i = 0; i < g.subgroups.size(); ++i)
      if (!srdf.find_group(g.subgroups[i]))
        throw ParseError(location(g.subgroups_where, i, g.where),
                         "group '" + g.name + "' includes group '" + g.subgroups[i] +
                             "', which the SRDF does not define (groups: " + group_list(srdf) +
                             ")");
  for (const auto& st : srdf.group_states)
    if (!srdf.find_group(st.group))
      throw ParseError(st.where,
                       "group_state '" + st.name + "' is for group '" + st.group +
                           "', which the SRDF does not define (groups: " + group_list(srdf) + ")");
}

/// Throws a ParseError at the inclusion that closes a cycle of subgroups, naming the groups on it.
/// Each group is visited once, so the check is linear in the size of the SRDF.
void check_group_cycles(const Srdf& srdf) {
  std::map<std::string, int> state;  // absent: not seen, 1: on the current path, 2: done
  std::vector<std::string> path;
  std::function<void(const SrdfGroup&)> visit = [&](const SrdfGroup& g) {
    state[g.name] = 1;
    path.push_back(g.name);
    for (size_t i = 0; i < g.subgroups.size(); ++i) {
      const std::string& sub = g.subgroups[i];
      const auto it = state.find(sub);
      if (it != state.end() && it->second == 1) {
        std::string cycle;
        for (auto p = std::find(path.begin(), path.end(), sub); p != path.end(); ++p)
          cycle += "'" + *p + "' -> ";
        throw ParseError(location(g.subgroups_where, i, g.where),
                         "group '" + sub + "' includes itself (" + cycle + "'" + sub + "')");
      }
      if (it == state.end()) visit(*srdf.find_group(sub));
    }
    path.pop_back();
    state[g.name] = 2;
  };
  for (const auto& g : srdf.groups)
    if (!state.count(g.name)) visit(g);
}

/// The links from `link` up to the root, `link` first.
std::vector<int> ancestry(const RobotModel& model, int link) {
  std::vector<int> up{link};
  while (model.link(link).parent_joint >= 0) {
    link = model.joint(model.link(link).parent_joint).parent_link;
    up.push_back(link);
  }
  return up;
}

void check_chain(const RobotModel& model, const std::string& owner, const SrdfChain& c) {
  const std::string chain =
      "<chain base_link=\"" + c.base_link + "\" tip_link=\"" + c.tip_link + "\">";
  for (const std::string* l : {&c.base_link, &c.tip_link})
    if (!model.find_link(*l))
      throw ParseError(c.where, owner + ": " + chain + " names link '" + *l + "', which robot '" +
                                    model.name() + "' does not have");
  const int base = *model.find_link(c.base_link), tip = *model.find_link(c.tip_link);
  if (base == tip)
    throw ParseError(c.where, owner + ": " + chain +
                                  " has the same base_link and tip_link: expected a chain of at "
                                  "least one joint");
  const std::vector<int> above_tip = ancestry(model, tip);
  if (std::find(above_tip.begin(), above_tip.end(), base) != above_tip.end()) return;
  const std::vector<int> above_base = ancestry(model, base);
  if (std::find(above_base.begin(), above_base.end(), tip) != above_base.end())
    throw ParseError(c.where, owner + ": " + chain + " runs from the tip up to the base ('" +
                                  c.tip_link + "' is an ancestor of '" + c.base_link +
                                  "'): expected it base to tip, base_link=\"" + c.tip_link +
                                  "\" tip_link=\"" + c.base_link + "\"");
  int common = above_tip.back();
  for (int l : above_tip)
    if (std::find(above_base.begin(), above_base.end(), l) != above_base.end()) {
      common = l;
      break;
    }
  throw ParseError(c.where, owner + ": " + chain + ": '" + c.base_link + "' and '" + c.tip_link +
                                "' are not on one branch (they meet at '" +
                                model.link(common).name +
                                "'): expected base_link to be an ancestor of tip_link");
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
  srdf.where = {file, line_of(robot), 0};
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
  check_group_names(srdf);
  check_group_cycles(srdf);
  return srdf;
}

std::vector<std::string> validate_srdf(const RobotModel& model, const Srdf& srdf) {
  std::vector<std::string> warnings;
  if (!srdf.robot_name.empty() && srdf.robot_name != model.name()) {
    const std::string& urdf = model.provenance().source_file;
    warnings.push_back(srdf.where.str() + ": the SRDF is for robot '" + srdf.robot_name +
                       "', the URDF" + (urdf.empty() ? "" : " (" + urdf + ")") + " is robot '" +
                       model.name() + "'");
  }
  const auto unknown = [&](const std::string& owner, const char* what, const std::string& name) {
    return owner + " names " + what + " '" + name + "', which robot '" + model.name() +
           "' does not have";
  };
  for (const auto& g : srdf.groups) {
    const std::string owner = "group '" + g.name + "'";
    for (const auto& c : g.chains) check_chain(model, owner, c);
    for (size_t i = 0; i < g.joints.size(); ++i)
      if (!model.find_joint(g.joints[i]))
        throw ParseError(location(g.joints_where, i, g.where),
                         unknown(owner, "joint", g.joints[i]));
    for (size_t i = 0; i < g.links.size(); ++i)
      if (!model.find_link(g.links[i]))
        throw ParseError(location(g.links_where, i, g.where), unknown(owner, "link", g.links[i]));
  }
  for (const auto& st : srdf.group_states)
    for (const auto& [joint, value] : st.values)
      if (!model.find_joint(joint)) {
        const auto at = st.values_where.find(joint);
        throw ParseError(at == st.values_where.end() ? st.where : at->second,
                         unknown("group_state '" + st.name + "'", "joint", joint));
      }
  return warnings;
}

Srdf load_srdf(const std::filesystem::path& file) {
  return load_srdf_string(detail::read_file(file), file.string());
}

}  // namespace armkit
