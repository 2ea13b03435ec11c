#include "armkit/task/pick_place.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include "armkit/collision/collision_scene.hpp"
#include "armkit/core/error.hpp"
#include "armkit/core/random.hpp"
#include "armkit/ik/ik.hpp"
#include "armkit/kinematics/forward_kinematics.hpp"
#include "armkit/model/load.hpp"
#include "armkit/planning/planner.hpp"
#include "armkit/planning/timed_path.hpp"
#include "task_detail.hpp"

namespace armkit {

using namespace task_detail;

namespace {

class Pipeline {
 public:
  Pipeline(const Scenario& s, const ScenarioPlanOptions& o) : s_(s), o_(o) {}

  Plan run() {
    const auto t_setup = Clock::now();
    st_ = make_setup(s_);
    planner_ = std::make_unique<MotionPlanner>(*st_.world, st_.group);
    ctx_ = std::make_unique<CollisionContext>(*st_.world);
    plan_.scenario_name = s_.name;
    plan_.scenario_file = s_.source_file;
    plan_.robot_name = st_.model->name();
    plan_.robot_file = s_.robot_file.string();
    plan_.tip_link = st_.tip;
    plan_.base_link = st_.base;
    plan_.X_tip_tcp = s_.X_tip_tcp;
    plan_.open_width = s_.gripper.open_width;
    plan_.closed_width = s_.gripper.closed_width;
    for (int p : st_.group.positions)
      plan_.joint_names.push_back(
          st_.model->joint(st_.model->position_joints()[static_cast<size_t>(p)]).name);
    plan_.limits = group_limits(planner_->scene().model(), planner_->group());
    plan_.limits.velocity *= s_.velocity_scaling;
    plan_.limits.acceleration *= s_.acceleration_scaling;
    plan_.seed = o_.seed.value_or(s_.seed);
    settings_.planner = o_.planner.value_or(s_.planner);
    settings_.time_limit_s = s_.time_limit_s;
    settings_.resolution_rad = s_.resolution_rad;
    settings_.seed = plan_.seed;
    settings_.max_iterations = 400000;
    ik_ = make_ik_solver("armkit", st_.chain);
    plan_.setup_s = since(t_setup);

    const auto t0 = Clock::now();
    q_ = VecX::Zero(st_.model->num_positions());
    if (s_.start) {
      if (s_.start->size() != q_.size())
        throw ParseError(s_.start_where, "start: " + std::to_string(s_.start->size()) +
                                             " values, the robot has " + std::to_string(q_.size()));
      q_ = *s_.start;
    }
    if (!valid(q_)) {
      std::string what;
      for (const auto& p : st_.world->colliding_pairs(*ctx_, q_))
        what += " " + p.first + "/" + p.second;
      fail(-1, "", "start", "the start configuration is in collision:" + what);
      return finish(t0);
    }
    for (size_t t = 0; t < s_.tasks.size(); ++t)
      if (!run_task(static_cast<int>(t))) return finish(t0);
    plan_.success = true;
    return finish(t0);
  }

 private:
  Plan finish(Clock::time_point t0) {
    plan_.planning_s = since(t0);
    for (const auto& seg : plan_.segments) {
      plan_.motion_s += seg.trajectory.duration();
      plan_.path_length += path_length(seg.waypoints);
    }
    if (plan_.success && o_.validate) {
      const auto tv = Clock::now();
      plan_.validation = validate_plan(s_, plan_);
      plan_.validation_s = since(tv);
      if (!plan_.validation.empty()) {
        plan_.success = false;
        fail(-1, "", "validation", plan_.validation);
      }
    }
    return std::move(plan_);
  }

  void fail(int task, const std::string& object, const std::string& stage, const std::string& why) {
    plan_.failure = TaskFailure{task, object, stage, why};
  }

  std::vector<VecX> ik_all(const Pose& X, const VecX& near) {
    IkSettings is;
    is.mode = IkMode::kAll;
    is.budget_s = 0.05;
    is.max_iterations = 4000;
    is.seed = plan_.seed;
    const IkResult r = ik_->solve(X, st_.chain_of(near), is);
    std::vector<VecX> sols =
        r.solutions.empty() && r.solved() ? std::vector<VecX>{r.q} : r.solutions;
    const VecX c = st_.chain_of(near);
    std::sort(sols.begin(), sols.end(), [&](const VecX& a, const VecX& b) {
      return (a - c).cwiseAbs().maxCoeff() < (b - c).cwiseAbs().maxCoeff();
    });
    std::vector<VecX> out;
    for (const auto& s : sols) out.push_back(st_.with_chain(near, s));
    return out;
  }

  /// The object at X (world) touches no scene object and no other object where it now stands.
  bool place_is_free(const ScenarioShape& obj, const Pose& X) {
    for (const auto& sc : s_.scene)
      if (shapes_touch(obj.geometry, X, sc.geometry, sc.geometry.X_LG)) return false;
    // Called before the pick: every other object stands in the scene.
    for (const auto& o : s_.objects)
      if (o.id != obj.id && shapes_touch(obj.geometry, X, o.geometry, st_.world->object_pose(o.id)))
        return false;
    return true;
  }

  bool valid(const VecX& q) { return !st_.world->in_collision(*ctx_, q); }

  void allow_gripper(const std::string& object, bool allowed) {
    for (const char* part : {kFingerLeft, kFingerRight, kPalm})
      st_.world->set_allowed(part, object, allowed);
    for (const auto& l : st_.tip_body) st_.world->set_allowed(l, object, allowed);
  }
  std::vector<std::pair<std::string, std::string>> allowed_pairs(const std::string& object) const {
    std::vector<std::pair<std::string, std::string>> v;
    for (const char* part : {kFingerLeft, kFingerRight, kPalm}) v.emplace_back(part, object);
    for (const auto& l : st_.tip_body) v.emplace_back(l, object);
    return v;
  }

  void attach(const std::string& id, const VecX& q, double gap, Pose* X_LO_out = nullptr) {
    const Pose X_WO = st_.world->object_pose(id);
    const Pose X_LO = st_.link_pose(q, st_.tip).inverse() * X_WO;
    SceneObjectDescription o = object_desc(id);
    st_.world->remove_object(id);
    st_.world->attach_object(o, st_.tip, X_LO, st_.tip_body);
    st_.set_gap(gap);
    if (X_LO_out) *X_LO_out = X_LO;
  }
  void release(const std::string& id, const VecX& q) {
    st_.world->detach_object(id, q);
    st_.set_gap(s_.gripper.open_width);
  }
  /// Undo an attach: the object back where it was.
  void unattach(const std::string& id, const Pose& X_WO) {
    st_.world->remove_object(id);
    SceneObjectDescription o = object_desc(id);
    o.X_WO = X_WO;
    st_.world->add_object(o);
    st_.set_gap(s_.gripper.open_width);
  }
  SceneObjectDescription object_desc(const std::string& id) const {
    for (const auto& o : s_.objects)
      if (o.id == id) {
        SceneObjectDescription d = as_object(o);
        d.X_WO = Pose::Identity();
        return d;
      }
    throw InvalidArgument("no object '" + id + "'");
  }

  /// Times a path and records it as a segment.
  bool add_segment(SegmentKind kind, int task, const std::string& object,
                   const std::vector<VecX>& path, double gap, const std::vector<std::string>& held,
                   bool allowed, Clock::time_point t0) {
    PlanSegment seg;
    seg.kind = kind;
    seg.task = task;
    seg.object = object;
    seg.held = held;
    seg.gap = gap;
    if (allowed) seg.allowed = allowed_pairs(object);
    TimedPathSettings ts;
    ts.resolution_rad = s_.resolution_rad;
    const auto tt = Clock::now();
    const TimedPathResult r =
        time_path(planner_->scene(), planner_->group(), path, plan_.limits, ts);
    plan_.stage_s["timing"] += since(tt);
    if (!r.ok()) {
      fail(task, object, std::string("timing ") + to_string(kind),
           r.message.empty() ? r.timing.diagnostics.message : r.message);
      return false;
    }
    seg.waypoints = r.waypoints;
    seg.trajectory = r.timing.trajectory;
    seg.planning_s = since(t0);
    plan_.segments.push_back(std::move(seg));
    return true;
  }

  // The reason of the attempt that got furthest, for the failure message.
  struct Why {
    int rank = -1;
    std::string text;
    void note(int r, std::string t) {
      if (r >= rank) {
        rank = r;
        text = std::move(t);
      }
    }
  };

  bool run_task(int t) {
    const PickPlaceTask& task = s_.tasks[static_cast<size_t>(t)];
    const std::string& id = task.object;
    const ScenarioShape* shape = nullptr;
    for (const auto& o : s_.objects)
      if (o.id == id) shape = &o;
    const Pose X_WO = st_.world->object_pose(id);
    const Vec3 up = s_.up;
    CartesianSettings cs;
    cs.resolution_rad = s_.resolution_rad;

    // Where the object may go.
    std::vector<Pose> targets;
    SplitMix64 rng{plan_.seed * 7919 + static_cast<std::uint64_t>(t)};
    const Mat3 R_place =
        task.place.rpy
            ? rotation_from_rpy(task.place.rpy->x(), task.place.rpy->y(), task.place.rpy->z())
            : X_WO.linear();
    const int n_targets = task.place.is_region ? 16 : 1;
    for (int k = 0; k < n_targets; ++k) {
      // A region: its centre, its corners and edge midpoints, then random points.
      Vec3 p = task.place.xyz;
      if (task.place.is_region && k > 0 && k < 9) {
        static constexpr double kPattern[8][2] = {{-1, -1}, {1, 1}, {-1, 1}, {1, -1},
                                                  {-1, 0},  {1, 0}, {0, -1}, {0, 1}};
        p += task.place.region_axes * Vec3(0.5 * kPattern[k - 1][0] * task.place.region_size.x(),
                                           0.5 * kPattern[k - 1][1] * task.place.region_size.y(),
                                           0.0);
      } else if (task.place.is_region && k >= 9) {
        Vec3 offset;
        for (int i = 0; i < 3; ++i) offset[i] = (rng.uniform() - 0.5) * task.place.region_size[i];
        p += task.place.region_axes * offset;
      }
      Pose X = Pose::Identity();
      X.linear() = R_place;
      X.translation() = p;
      if (!place_is_free(*shape, X)) continue;
      targets.push_back(X);
    }
    if (targets.empty()) {
      fail(t, id, "place",
           "every place pose tried puts the object inside the scene or another object");
      return false;
    }
    // A grasp is only worth trying when the place can be reached holding the object that way.
    auto place_reachable = [&](const Grasp& g) {
      const Pose X_OT_g = X_WO.inverse() * g.X_WT;
      for (const Pose& X_WO_place : targets) {
        const Pose X_WT_place = X_WO_place * X_OT_g;
        if (!ik_all(X_WT_place, q_).empty() &&
            !ik_all(translate(up * s_.grasp.approach) * X_WT_place, q_).empty())
          return true;
      }
      return false;
    };

    // Pick: a grasp whose approach and lift work, then the transit to it.
    auto t0 = Clock::now();
    Why why;
    why.note(0, "no grasp fits between the open fingers");
    Grasp chosen;
    std::vector<VecX> transit, approach, lift;
    bool found = false;
    for (const Grasp& g :
         grasp_candidates(shape->geometry, X_WO, s_.grasp.strategy, s_.gripper, s_.X_world_base)) {
      if (g.width >= s_.gripper.open_width - 1e-3) continue;
      if (!place_reachable(g)) {
        why.note(1, "no grasp lets the arm reach both the object and its place");
        continue;
      }
      const Pose X_pre = g.X_WT * translate(Vec3(0, 0, -s_.grasp.approach));
      const auto pres = ik_all(X_pre, q_);
      if (pres.empty()) {
        why.note(2, "no IK solution for the pre-grasp pose");
        continue;
      }
      for (size_t k = 0; k < pres.size() && k < 6 && !found; ++k) {
        if (!valid(pres[k])) {
          why.note(3, "every pre-grasp configuration is in collision");
          continue;
        }
        allow_gripper(id, true);
        auto tc = Clock::now();
        const CartesianResult a = planner_->plan_cartesian(pres[k], st_.chain, g.X_WT, cs);
        plan_.stage_s["approach"] += since(tc);
        if (!a.success()) {
          allow_gripper(id, false);
          why.note(4, "approach: " + a.message);
          continue;
        }
        attach(id, a.path.back(), g.width);
        tc = Clock::now();
        const CartesianResult l = planner_->plan_cartesian(
            a.path.back(), st_.chain, translate(up * s_.grasp.lift) * g.X_WT, cs);
        plan_.stage_s["lift"] += since(tc);
        unattach(id, X_WO);
        if (!l.success()) {
          allow_gripper(id, false);
          why.note(5, "lift: " + l.message);
          continue;
        }
        allow_gripper(id, false);
        tc = Clock::now();
        const PlanResult tr = planner_->plan(q_, {pres[k]}, settings_);
        plan_.stage_s["transit"] += since(tc);
        if (!tr.success()) {
          why.note(6, "transit to the pre-grasp: " + std::string(to_string(tr.status)) + " " +
                          tr.message);
          continue;
        }
        transit = tr.path;
        approach = a.path;
        lift = l.path;
        chosen = g;
        found = true;
      }
      if (found) break;
    }
    if (!found) {
      fail(t, id, "grasp", why.text);
      return false;
    }
    if (!add_segment(SegmentKind::kTransit, t, id, transit, s_.gripper.open_width, {}, false, t0))
      return false;
    allow_gripper(id, true);
    t0 = Clock::now();
    if (!add_segment(SegmentKind::kApproach, t, id, approach, s_.gripper.open_width, {}, true, t0))
      return false;
    GripperEvent close;
    close.type = GripperEvent::Type::kClose;
    close.object = id;
    close.link = st_.tip;
    close.mass = shape->mass;
    close.gap = chosen.width;
    attach(id, approach.back(), chosen.width, &close.X_LO);
    plan_.segments.back().event = close;
    t0 = Clock::now();
    if (!add_segment(SegmentKind::kLift, t, id, lift, chosen.width, {id}, true, t0)) return false;
    q_ = lift.back();

    // Place: a target whose straight placing and retreat work, then the transit to it.
    t0 = Clock::now();
    const Pose X_OT = X_WO.inverse() * chosen.X_WT;
    why = Why{};
    why.note(0, "no place target");
    found = false;
    std::vector<VecX> place, retreat;
    Pose placed;
    for (const Pose& X_WO_place : targets) {
      const Pose X_WT_place = X_WO_place * X_OT;
      const auto pres = ik_all(translate(up * s_.grasp.approach) * X_WT_place, q_);
      if (pres.empty()) {
        why.note(2, "no IK solution for the pre-place pose");
        continue;
      }
      for (size_t k = 0; k < pres.size() && k < 6 && !found; ++k) {
        if (!valid(pres[k])) {
          why.note(3, "every pre-place configuration is in collision");
          continue;
        }
        auto tc = Clock::now();
        const CartesianResult pl = planner_->plan_cartesian(pres[k], st_.chain, X_WT_place, cs);
        plan_.stage_s["place"] += since(tc);
        if (!pl.success()) {
          why.note(4, "place: " + pl.message);
          continue;
        }
        release(id, pl.path.back());
        tc = Clock::now();
        const CartesianResult rt = planner_->plan_cartesian(
            pl.path.back(), st_.chain, X_WT_place * translate(Vec3(0, 0, -s_.grasp.retreat)), cs);
        plan_.stage_s["retreat"] += since(tc);
        attach(id, pl.path.back(), chosen.width);  // undo the release
        if (!rt.success()) {
          why.note(5, "retreat: " + rt.message);
          continue;
        }
        tc = Clock::now();
        const PlanResult tr = planner_->plan(q_, {pres[k]}, settings_);
        plan_.stage_s["transit"] += since(tc);
        if (!tr.success()) {
          why.note(6, "transit to the pre-place: " + std::string(to_string(tr.status)) + " " +
                          tr.message);
          continue;
        }
        transit = tr.path;
        place = pl.path;
        retreat = rt.path;
        placed = X_WO_place;
        found = true;
      }
      if (found) break;
    }
    if (!found) {
      fail(t, id, "place", why.text);
      return false;
    }
    if (!add_segment(SegmentKind::kTransit, t, id, transit, chosen.width, {id}, true, t0))
      return false;
    t0 = Clock::now();
    if (!add_segment(SegmentKind::kPlace, t, id, place, chosen.width, {id}, true, t0)) return false;
    GripperEvent open;
    open.type = GripperEvent::Type::kOpen;
    open.object = id;
    open.gap = s_.gripper.open_width;
    release(id, place.back());
    plan_.segments.back().event = open;
    t0 = Clock::now();
    if (!add_segment(SegmentKind::kRetreat, t, id, retreat, s_.gripper.open_width, {}, true, t0))
      return false;
    allow_gripper(id, false);
    q_ = retreat.back();
    (void)placed;
    return true;
  }

  const Scenario& s_;
  ScenarioPlanOptions o_;
  Setup st_;
  std::unique_ptr<MotionPlanner> planner_;
  std::unique_ptr<CollisionContext> ctx_;  // for this pipeline's own checks
  std::unique_ptr<IkSolver> ik_;
  PlannerSettings settings_;
  Plan plan_;
  VecX q_;
};

}  // namespace

Plan plan_scenario(const Scenario& scenario, const ScenarioPlanOptions& options) {
  return Pipeline(scenario, options).run();
}

std::string validate_plan(const Scenario& s, const Plan& plan) {
  Setup st = make_setup(s);
  const RobotModel& m = *st.model;
  CollisionContext ctx(*st.world);
  std::vector<std::pair<std::string, std::string>> allowed;
  VecX prev_end;
  const auto& pos = st.group.positions;
  for (size_t k = 0; k < plan.segments.size(); ++k) {
    const PlanSegment& seg = plan.segments[k];
    const std::string where =
        "segment " + std::to_string(k) + " (" + to_string(seg.kind) + " of '" + seg.object + "')";
    for (const auto& [a, b] : allowed) st.world->set_allowed(a, b, false);
    allowed = seg.allowed;
    for (const auto& [a, b] : allowed) st.world->set_allowed(a, b, true);
    st.set_gap(seg.gap);
    const CubicTrajectory& tr = seg.trajectory;
    if (tr.dof() != static_cast<int>(pos.size()))
      return where + ": trajectory has the wrong joint count";
    const double viol = max_limit_violation(tr, plan.limits);
    if (viol > 1e-9) return where + ": limit exceeded by " + std::to_string(viol) + " (normalised)";
    VecX full = seg.waypoints.front();
    const VecX start = tr.position_at(0.0);
    if (prev_end.size() > 0 && (start - prev_end).cwiseAbs().maxCoeff() > 1e-9)
      return where + ": does not start where the previous segment ended";
    double vmax = 0.0;
    for (Eigen::Index j = 0; j < plan.limits.velocity.size(); ++j)
      vmax = std::max(vmax, plan.limits.velocity[j]);
    const double dt = s.resolution_rad / vmax * (1.0 - 1e-6);
    const double T = tr.duration();
    const int n = static_cast<int>(std::ceil(T / dt));
    const VecX lo = m.lower_limits(), hi = m.upper_limits();
    for (int i = 0; i <= n; ++i) {
      const VecX g = tr.position_at(std::min(T, i * dt));
      for (size_t j = 0; j < pos.size(); ++j) {
        full[pos[j]] = g[static_cast<Eigen::Index>(j)];
        if (full[pos[j]] < lo[pos[j]] - 1e-9 || full[pos[j]] > hi[pos[j]] + 1e-9)
          return where + ": joint '" + plan.joint_names[j] +
                 "' leaves its position limits at t = " + std::to_string(std::min(T, i * dt)) +
                 " s";
      }
      if (st.world->in_collision_exact(ctx, full)) {
        std::string what;
        for (const auto& p : st.world->colliding_pairs(ctx, full))
          what += " " + p.first + "/" + p.second;
        return where + ": collides at t = " + std::to_string(std::min(T, i * dt)) + " s:" + what;
      }
    }
    prev_end = tr.position_at(T);
    if (seg.event.type == GripperEvent::Type::kClose) {
      SceneObjectDescription o;
      for (const auto& obj : s.objects)
        if (obj.id == seg.event.object) o = as_object(obj);
      o.X_WO = Pose::Identity();
      st.world->remove_object(seg.event.object);
      st.world->attach_object(o, seg.event.link, seg.event.X_LO, st.tip_body);
      st.set_gap(seg.event.gap);
    } else if (seg.event.type == GripperEvent::Type::kOpen) {
      st.world->detach_object(seg.event.object, full);
      st.set_gap(seg.event.gap);
    }
  }
  return {};
}

}  // namespace armkit
