"""IK: every solver and mode, single and batched over (N, 4, 4) and (N, 7) poses, on threads."""

import threading

import numpy as np
import pytest

import armkit


def reachable(chain, n, seed=3):
    rng = np.random.default_rng(seed)
    lo, hi = chain.lower, chain.upper
    q = rng.uniform(lo + 0.2 * (hi - lo), hi - 0.2 * (hi - lo), size=(n, chain.dof))
    return q, chain.fk_batch(q)


def within(chain, poses, q, tol=1e-4):
    return all(np.abs(armkit.pose_error(poses[i], chain.fk(q[i]))).max() < tol for i in range(len(q)))


def solvers_for(chain):
    names = []
    for name in armkit.ik_solver_names():
        if name == "analytic" and not armkit.analytic_ik_applies(chain)[0]:
            continue
        names.append(name)
    return names


@pytest.mark.parametrize("mode", [armkit.IkMode.FIRST, armkit.IkMode.CLOSEST_TO_SEED, armkit.IkMode.ALL])
def test_every_solver_in_every_mode(chain, mode):
    _, poses = reachable(chain, 3)
    settings = armkit.IkSettings(budget_s=0.05, mode=mode)
    for name in solvers_for(chain):
        solver = armkit.IkSolver(chain, name)
        assert solver.name == name
        solved = 0
        for X in poses:
            r = solver.solve(X, settings=settings)
            assert r["status"] in (armkit.IkStatus.SOLVED, armkit.IkStatus.NO_SOLUTION_IN_BUDGET,
                                   armkit.IkStatus.UNREACHABLE)
            if r["solved"]:
                solved += 1
                assert np.abs(armkit.pose_error(X, chain.fk(r["q"]))).max() < 1e-4
                for q in r["solutions"]:
                    assert np.abs(armkit.pose_error(X, chain.fk(q))).max() < 1e-4
        if name in ("armkit", "lm", "analytic"):
            assert solved == len(poses), name


def test_batch_of_matrices_and_of_seven_vectors_on_threads(chain):
    _, poses = reachable(chain, 200)
    seven = np.stack([armkit.pose_to_xyz_quat(X) for X in poses])
    solver = armkit.IkSolver(chain, "armkit")
    settings = armkit.IkSettings(budget_s=0.05)
    one = solver.solve_batch(poses, settings=settings, threads=1)
    two = solver.solve_batch(seven, settings=settings, threads=3)
    assert one["q"].shape == (200, chain.dof)
    assert one["solved"].all() and two["solved"].all()
    assert within(chain, poses, one["q"]) and within(chain, poses, two["q"])
    # Same seeds and settings on other threads: the same answers.
    np.testing.assert_allclose(one["q"], two["q"], atol=1e-9)
    first = solver.solve(poses[7], settings=settings)
    np.testing.assert_allclose(first["q"], one["q"][7], atol=1e-12)


def test_batch_with_per_pose_seeds_and_all_solutions(chain):
    q, poses = reachable(chain, 10)
    solver = armkit.IkSolver(chain, "armkit")
    r = solver.solve_batch(poses, seeds=q + 0.01, settings=armkit.IkSettings(mode=armkit.IkMode.CLOSEST_TO_SEED,
                                                                                 budget_s=0.01))
    assert r["solved"].all()
    assert np.abs(r["q"] - q).max() < 0.1  # the closest to a seed next to the truth
    assert len(r["solutions"]) == 10 and all(s.shape[1] == chain.dof for s in r["solutions"])


def test_unsolved_rows_are_nan(chain):
    far = np.eye(4)
    far[:3, 3] = [5.0, 0, 0]
    r = armkit.IkSolver(chain, "lm").solve_batch(np.stack([far]), settings=armkit.IkSettings(budget_s=0.002))
    assert not r["solved"][0] and np.isnan(r["q"][0]).all()


def test_bad_input_is_an_error(chain):
    solver = armkit.IkSolver(chain, "armkit")
    with pytest.raises(armkit.InvalidArgument):
        solver.solve(np.full((4, 4), np.nan))
    with pytest.raises(armkit.InvalidArgument):
        solver.solve_batch(np.zeros((3, 5)))
    with pytest.raises(armkit.InvalidArgument):
        armkit.IkSolver(chain, "no_such_solver")


def test_python_threads_run_solves_in_parallel_without_corruption(chain):
    _, poses = reachable(chain, 100)
    solver = armkit.IkSolver(chain, "armkit")
    want = solver.solve_batch(poses)["q"]
    out = [None, None]

    def work(k):
        out[k] = solver.solve_batch(poses)["q"]

    threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    np.testing.assert_allclose(out[0], want)
    np.testing.assert_allclose(out[1], want)


def test_velocity_ik_follows_a_twist(chain):
    q = np.array([0.2, -0.4, 0.6, 0.3, -0.2, 0.1])
    twist = np.array([0.01, 0, 0, 0, 0, 0])
    r = armkit.velocity_ik(chain, q, twist)
    # Damped least squares: the twist up to the damping near singularities.
    np.testing.assert_allclose(chain.jacobian(q) @ r["qdot"], twist, atol=5e-5)
    assert r["manipulability"] > 0


def test_a_batch_releases_the_gil(chain):
    """Python code runs on another thread while a batch solves (it could not if the GIL were held)."""
    import time

    _, poses = reachable(chain, 20000)
    solver = armkit.IkSolver(chain, "armkit")
    span = {}

    def work():
        span["start"] = time.perf_counter()
        solver.solve_batch(poses)
        span["end"] = time.perf_counter()

    t = threading.Thread(target=work)
    ticks = []
    t.start()
    while t.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    t.join()
    inside = [x for x in ticks if span["start"] + 0.01 < x < span["end"] - 0.01]
    assert span["end"] - span["start"] < 0.05 or len(inside) >= 3
