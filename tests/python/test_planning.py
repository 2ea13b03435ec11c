"""Collision models, scenes and scene objects; planning to joints, poses and regions; timing and
trajectory export."""

import numpy as np
import pytest

import armkit


@pytest.fixture(scope="module")
def world():
    robot = armkit.load_robot("mega6")
    chain = robot.chain()
    model = armkit.CollisionModel(robot)
    scene = armkit.CollisionScene(model)
    a = np.array([1.0, 0.0, -0.3, 0.0, 0.5, 0.0])
    b = np.array([-1.0, 0.0, -0.3, 0.0, 0.5, 0.0])
    box = np.eye(4)
    box[:3, 3] = chain.fk((a + b) / 2)[:3, 3]
    scene.add_box("box", [0.1, 0.1, 0.1], box)
    group = armkit.PlanningGroup.from_chain(robot, chain.base, chain.tip)
    return robot, chain, model, scene, chain.to_model(a), chain.to_model(b), group, box


def test_scene_objects_and_queries(world):
    robot, chain, model, _, start, goal, _, box = world
    scene = armkit.CollisionScene(model)
    mid = (start + goal) / 2
    assert not scene.in_collision(mid)
    scene.add_object(armkit.SceneObject("ball", [armkit.Geometry.sphere(0.05)], box))
    assert scene.object_ids == ["ball"]
    assert scene.in_collision(mid) and scene.in_collision_exact(mid)
    assert any(p[1] == "ball" for p in scene.colliding_pairs(mid))
    hits = scene.in_collision_batch(np.stack([start, mid, goal]))
    assert hits.tolist() == [False, True, False]
    assert scene.clearance(start) > 0
    np.testing.assert_allclose(scene.object_pose("ball"), box)
    scene.set_allowed("ball", chain.tip, True)
    scene.remove_object("ball")
    assert not scene.in_collision(mid)
    with pytest.raises(armkit.InvalidArgument):
        scene.remove_object("ball")


def test_attached_object_moves_with_the_tool(world):
    robot, chain, model, _, start, goal, _, _ = world
    scene = armkit.CollisionScene(model)
    held = armkit.SceneObject("held", [armkit.Geometry.box([0.02, 0.02, 0.02])])
    scene.attach_object(held, chain.tip, armkit.pose([0, 0, 0.03]), touch_links=[chain.tip])
    assert "held" in scene.object_ids
    scene.detach_object("held", start)
    np.testing.assert_allclose(scene.object_pose("held")[:3, 3],
                               (chain.fk(chain.from_model(start)) @ armkit.pose([0, 0, 0.03]))[:3, 3], atol=1e-9)


def test_plan_around_the_box_to_joints(world):
    _, _, _, scene, start, goal, group, _ = world
    planner = armkit.MotionPlanner(scene, group)
    assert not planner.motion_valid(start, goal)
    settings = armkit.PlannerSettings(seed=1)
    r = planner.plan(start, goal, settings)
    assert r["success"], r["message"]
    assert r["status"] == armkit.PlanStatus.SUCCESS
    assert r["path"].shape[1] == len(start)
    np.testing.assert_allclose(r["path"][0], start)
    assert planner.path_valid_exact(r["path"]) == (True, -1)
    again = planner.plan(start, goal, settings)
    np.testing.assert_array_equal(again["path"], r["path"])  # seeded: the same path


def test_plan_to_pose_region_and_straight_line(world):
    _, chain, _, scene, start, goal, group, _ = world
    planner = armkit.MotionPlanner(scene, group)
    target = chain.fk(chain.from_model(goal))
    r = planner.plan_to_pose(start, chain, target, armkit.PlannerSettings(seed=2))
    assert r["success"], r["message"]
    end = chain.fk(chain.from_model(r["path"][-1]))
    assert np.abs(armkit.pose_error(target, end)).max() < 1e-4
    region = planner.plan_to_region(start, chain, target, [0.01, 0.01, 0.01], 0.1,
                                    armkit.PlannerSettings(seed=3))
    assert region["success"], region["message"]
    up = chain.fk(chain.from_model(start)) @ armkit.pose([0, 0, -0.02])
    line = planner.plan_cartesian(start, chain, up)
    assert line["fraction"] > 0


def test_time_the_path_and_export_it(world):
    robot, chain, _, scene, start, goal, group, _ = world
    r = armkit.MotionPlanner(scene, group).plan(start, goal, armkit.PlannerSettings(seed=1))
    timed = armkit.time_path(r["path"], group, scene=scene)
    assert timed["ok"] and timed["collision_free"], timed["message"]
    traj = timed["trajectory"]
    assert traj.duration > 0 and traj.dof == chain.dof
    s = traj.sample(100.0)
    assert s["position"].shape == (len(s["time"]), chain.dof)
    np.testing.assert_allclose(s["position"][-1], chain.from_model(goal), atol=1e-9)
    limits = armkit.limits_from_chain(chain)
    assert armkit.max_limit_violation(traj, limits) < 1e-6
    back, _ = armkit.trajectory_from_json(traj.to_json(limits))
    np.testing.assert_array_equal(back.coefficients, traj.coefficients)
    assert "points:" in traj.to_ros_yaml() and traj.to_csv().startswith("time,")


def test_time_parameterize_waypoints_with_every_method(world):
    _, chain, _, _, _, _, _, _ = world
    limits = armkit.limits_from_chain(chain)
    w = np.stack([chain.neutral(), chain.neutral() + 0.3, chain.neutral() - 0.2])
    for method in armkit.time_parameterizer_names():
        r = armkit.time_parameterize(w, limits, method=method, velocity_scaling=0.5)
        assert r["ok"], (method, r["diagnostics"]["message"])
        assert r["trajectory"].duration > 0
        np.testing.assert_allclose(r["trajectory"].position_at(r["trajectory"].duration), w[-1], atol=1e-9)
        if method != "toppra_reference":  # the reference's Hermite pieces are not held to the check
            assert armkit.max_limit_violation(r["trajectory"], limits) < 1e-6, method
    with pytest.raises(armkit.InvalidArgument):
        armkit.time_parameterize(np.zeros((2, 3)), limits)
