// `check_scenario`: every problem of a scenario file, without planning.

#include "armkit/ik/ik.hpp"
#include "armkit/task/scenario.hpp"
#include "task_detail.hpp"

namespace armkit {

using namespace task_detail;

namespace {

std::string at(const SourceLocation& w, const std::string& msg) {
  return w.str() + ": " + msg;
}

bool reachable(IkSolver& ik, const Setup& st, const std::vector<Grasp>& grasps, double open_width,
               bool* fits) {
  IkSettings is;
  is.budget_s = 0.02;
  is.max_iterations = 2000;
  *fits = false;
  for (const Grasp& g : grasps) {
    if (g.width >= open_width - 1e-3) continue;
    *fits = true;
    if (ik.solve(g.X_WT, st.chain->neutral(), is).solved()) return true;
  }
  return false;
}

}  // namespace

std::vector<std::string> check_scenario(const std::filesystem::path& file) {
  std::vector<std::string> errors;
  Scenario s;
  try {
    s = read_scenario(file, &errors);
  } catch (const Error& e) {
    errors.push_back(e.what());
    return errors;
  }
  // Checks that build on the file's values are not run on values the reader refused (they would
  // report follow-on errors, e.g. an object wider than a gripper of negative width).
  if (s.robot_file.empty() || !errors.empty()) return errors;
  Setup st;
  try {
    st = make_setup(s);
  } catch (const ParseError& e) {
    errors.push_back(e.what());  // it names its own place
    return errors;
  } catch (const Error& e) {
    errors.push_back(at(s.robot_where, std::string("robot: ") + e.what()));
    return errors;
  }
  const RobotModel& m = *st.model;
  // The start.
  CollisionContext ctx(*st.world);
  VecX q = VecX::Zero(m.num_positions());
  if (s.start) {
    if (s.start->size() != q.size()) {
      errors.push_back(at(s.start_where, "start: " + std::to_string(s.start->size()) +
                                             " values, the robot has " + std::to_string(q.size())));
    } else {
      q = *s.start;
      const VecX lo = m.lower_limits(), hi = m.upper_limits();
      for (int i = 0; i < q.size(); ++i)
        if (q[i] < lo[i] || q[i] > hi[i])
          errors.push_back(
              at(s.start_where, "start[" + std::to_string(i) + "]: " + std::to_string(q[i]) +
                                    " is outside the limits [" + std::to_string(lo[i]) + ", " +
                                    std::to_string(hi[i]) + "]"));
    }
  }
  const bool start_usable = !s.start || s.start->size() == m.num_positions();
  if (start_usable && st.world->in_collision(ctx, q)) {
    std::string what;
    for (const auto& p : st.world->colliding_pairs(ctx, q)) what += " " + p.first + "/" + p.second;
    errors.push_back(at(s.start_where.file.empty() ? s.robot_where : s.start_where,
                        "the start configuration is in collision:" + what));
  }
  // Objects inside obstacles or each other; place poses inside obstacles.
  for (size_t i = 0; i < s.objects.size(); ++i) {
    const auto& o = s.objects[i];
    for (const auto& sc : s.scene)
      if (shapes_touch(o.geometry, o.geometry.X_LG, sc.geometry, sc.geometry.X_LG))
        errors.push_back(at(o.where, "object '" + o.id + "' intersects scene object '" + sc.id +
                                         "' (leave a gap, e.g. 1 mm above a table)"));
    for (size_t k = i + 1; k < s.objects.size(); ++k)
      if (shapes_touch(o.geometry, o.geometry.X_LG, s.objects[k].geometry,
                       s.objects[k].geometry.X_LG))
        errors.push_back(
            at(o.where, "object '" + o.id + "' intersects object '" + s.objects[k].id + "'"));
  }
  auto ik = make_ik_solver("armkit", st.chain);
  for (const auto& task : s.tasks) {
    const ScenarioShape* o = nullptr;
    for (const auto& obj : s.objects)
      if (obj.id == task.object) o = &obj;
    if (!o) continue;  // reported by the reader
    bool fits = false;
    if (!reachable(*ik, st,
                   grasp_candidates(o->geometry, o->geometry.X_LG, s.grasp.strategy, s.gripper,
                                    s.X_world_base),
                   s.gripper.open_width, &fits))
      errors.push_back(at(o->where, fits ? "object '" + o->id +
                                               "' is out of reach: no IK solution "
                                               "for any grasp"
                                         : "object '" + o->id +
                                               "' is wider than the open "
                                               "gripper (" +
                                               std::to_string(s.gripper.open_width) + " m)"));
    Pose X_place = Pose::Identity();
    X_place.linear() = task.place.rpy ? rotation_from_rpy(task.place.rpy->x(), task.place.rpy->y(),
                                                          task.place.rpy->z())
                                      : o->geometry.X_LG.linear();
    X_place.translation() = task.place.xyz;
    if (!task.place.is_region)
      for (const auto& sc : s.scene)
        if (shapes_touch(o->geometry, X_place, sc.geometry, sc.geometry.X_LG))
          errors.push_back(at(task.place.where, "placing '" + o->id +
                                                    "' here puts it inside scene "
                                                    "object '" +
                                                    sc.id + "'"));
    if (!reachable(
            *ik, st,
            grasp_candidates(o->geometry, X_place, s.grasp.strategy, s.gripper, s.X_world_base),
            s.gripper.open_width, &fits))
      errors.push_back(at(task.place.where, "the place pose of '" + o->id + "' is out of reach"));
  }
  return errors;
}

}  // namespace armkit
