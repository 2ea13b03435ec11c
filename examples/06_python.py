"""armkit from Python: load the shipped arm, FK and a Jacobian, IK for 1000 poses on two
threads, a plan around a box, its timing and ROS export, and your own IK solver benchmarked
beside armkit's under protocol A.

    PYTHONPATH=build/python python3 examples/06_python.py
"""

import sys

import numpy as np

import armkit

robot = armkit.load_robot("mega6")  # a URDF or DH file, or a shipped robot's name
chain = robot.chain()  # root link -> tool link
q = np.array([0.3, -0.2, 0.4, 0.1, -0.5, 0.2])
X = chain.fk(q)  # (4, 4) tool pose in the base frame
J = chain.jacobian(q)  # (6, dof): linear rows, then angular
print(f"{robot.name}: {chain.dof} joints, tool at {X[:3, 3].round(3)} m, |J| = {np.linalg.norm(J):.3f}")

# IK for a batch of reachable poses, (N, 4, 4) or (N, 7) [x, y, z, qx, qy, qz, qw], two threads.
rng = np.random.default_rng(1)
lo, hi = chain.lower, chain.upper
targets = chain.fk_batch(rng.uniform(lo + 0.2 * (hi - lo), hi - 0.2 * (hi - lo), size=(1000, chain.dof)))
ik = armkit.IkSolver(chain, "armkit")
r = ik.solve_batch(targets, threads=2)
print(f"IK: {r['solved'].mean():.1%} of {len(targets)} poses solved, "
      f"median {1e6 * np.median(r['elapsed_s']):.0f} us per pose")

# Plan around a box in the middle of the straight joint-space line, then time the path.
scene = armkit.CollisionScene(armkit.CollisionModel(robot))
a, b = np.array([1.0, 0, -0.3, 0, 0.5, 0]), np.array([-1.0, 0, -0.3, 0, 0.5, 0])
scene.add_box("box", [0.1, 0.1, 0.1], armkit.pose(chain.fk((a + b) / 2)[:3, 3]))
group = armkit.PlanningGroup.from_chain(robot, chain.base, chain.tip)
planner = armkit.MotionPlanner(scene, group)
plan = planner.plan(chain.to_model(a), chain.to_model(b), armkit.PlannerSettings(seed=1))
timed = armkit.time_path(plan["path"], group, scene=scene)
print(f"plan: {plan['status'].name}, {len(plan['path'])} waypoints, {plan['length']:.2f} rad; "
      f"timed {timed['trajectory'].duration:.2f} s, "
      f"{len(timed['trajectory'].to_ros_yaml().splitlines())} lines of JointTrajectory YAML")


def my_solver(target, seed):
    """Damped least squares in numpy: returns q (dof,) or None."""
    q = seed.copy()
    for _ in range(100):
        e = armkit.pose_error(target, chain.fk(q))
        if np.abs(e).max() < 1e-6:
            return q
        Jq = chain.jacobian(q)
        q = np.clip(q + Jq.T @ np.linalg.solve(Jq @ Jq.T + 1e-4 * np.eye(6), e), lo, hi)
    return None


report = armkit.bench.ik("mega6", solvers=["armkit"], solver=my_solver, samples=200, budget_ms=20)
for row in report["results"]:
    print(f"  {row['solver']:10s} solved {row['solve_rate']:.1%}, mean {row['mean_ms']:.3f} ms, "
          f"wrong {row['wrong']}")
ok = r["solved"].all() and plan["success"] and timed["ok"] and report["results"][1]["wrong"] == 0
sys.exit(0 if ok else 1)
