"""Scenario planning (armkit.task), plan files, and execution on the simulated arm."""

import json

import numpy as np

import armkit
from conftest import SOURCE

SCENARIO = SOURCE / "scenarios/mega6/pick_place.yaml"


def test_plan_a_scenario_validate_it_and_read_it_back(tmp_path):
    scenario = armkit.load_scenario(str(SCENARIO))
    assert scenario.num_tasks >= 1 and scenario.objects
    assert armkit.check_scenario(str(SCENARIO)) == []
    plan = armkit.plan_scenario(scenario)
    assert plan.success, plan.failure
    assert plan.validation == "" and armkit.validate_plan(scenario, plan) == ""
    kinds = [s["kind"] for s in plan.segments]
    assert "transit" in kinds and "approach" in kinds
    assert any(s["event"]["type"] == "close" for s in plan.segments)
    assert plan.motion_s > 0
    again = armkit.plan_scenario(scenario)
    for a, b in zip(again.segments, plan.segments, strict=True):  # seeded: the same motions
        np.testing.assert_array_equal(a["trajectory"].coefficients, b["trajectory"].coefficients)
    assert json.loads(plan.to_json())["format"] == "armkit_plan"
    f = tmp_path / "plan.json"
    plan.write(str(f))
    read = armkit.read_plan(str(f))
    assert read.joint_names == plan.joint_names and len(read.segments) == len(plan.segments)


def test_a_bad_scenario_is_reported_with_its_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nrobot: mega6\nscene: 3\n")
    problems = armkit.check_scenario(str(bad))
    assert problems and problems[0].startswith(str(bad) + ":")


def test_execute_on_the_simulated_arm_gives_the_report_as_a_dict():
    plan = armkit.plan_scenario(armkit.load_scenario(str(SCENARIO)))
    report = armkit.execute(plan, driver="sim", noise_seed=1)
    assert isinstance(report, dict)
    assert report["completed"], report.get("fault")
    assert report["format"] == "armkit_execution"
    assert np.isfinite(report["ee_max_mm"]) if "ee_max_mm" in report else True
