"""The benchmarks as functions returning the dicts of their JSON (armkit's CLI writes the same
JSON with --json).

``plan`` and ``ik`` take an optional ``dask.distributed.Client``: the (problem, seed) runs, or the
queries, are cut into consecutive shards that run on the client's workers, and the shards'
results are merged in order, so the merged result is the one-process run's for the same seeds;
only the measured times differ. The files (robots, problems) must be readable by every worker.
"""

import copy
import json
import time

from . import _armkit
from . import _dask

_bench = _armkit._bench

collision = _bench.collision
traj = _bench.traj
control = _bench.control
if hasattr(_bench, "link"):
    link = _bench.link

# The building blocks, for callers that shard in their own way.
IkBenchSettings = _bench.IkBenchSettings
IkBenchResult = _bench.IkBenchResult
PlanBenchSettings = _bench.PlanBenchSettings
PlanBenchResult = _bench.PlanBenchResult
ProblemFiles = _bench.ProblemFiles
find_problems = _bench.find_problems
merge_ik = _bench.merge_ik
merge_plan = _bench.merge_plan


def _python_solvers(solver, solver_name):
    if solver is None:
        return []
    if isinstance(solver, dict):
        return [(str(name), fn) for name, fn in solver.items()]
    if not callable(solver):
        raise TypeError("solver: expected a callable fn(target, seed) -> q or None, or a dict of them")
    return [(solver_name or getattr(solver, "__name__", "python"), solver)]


def ik(robot, base="", tip="", solver=None, *, solver_name=None, solvers=None, samples=10000,
       budget_ms=5.0, seed_mode="nominal", seed=42, tolerance=1e-5, rot_tolerance=-1.0, threads=0,
       budget_sweep=False, all_branches=False, samples_in="", samples_out="",
       csv_format="summary", quiet=True, client=None, shards=None, return_result=False):
    """Protocol A (ik-bench): `samples` random configurations within the limits, their FK poses as
    targets, each solver asked for each under `budget_ms`, every answer checked by an FK
    independent of the solvers.

    robot: a URDF, a DH YAML file or a shipped robot's name ("mega6"); base, tip: the chain
    (default: the root link, tool0). solvers: armkit's and KDL's solvers to measure by name
    (default, or empty: all that apply). solver: your own, a callable fn(target, seed) -> q or None with
    target a (4, 4) pose in the chain base frame and seed a (dof,) array, or a dict {name: fn};
    its row (named solver_name, default the function's name) is measured on the same queries.
    client: a dask.distributed.Client to shard the queries over (`shards` pieces, default four
    per worker thread); thread scaling (threads > 0) is not measured on a client.

    Returns the JSON of ik-bench as a dict; with return_result, (dict, IkBenchResult).
    """
    s = IkBenchSettings()
    s.urdf, s.base, s.tip = str(robot), base, tip
    s.samples, s.budget_ms, s.seed_mode, s.seed = samples, budget_ms, seed_mode, seed
    s.tolerance, s.rot_tolerance, s.threads = tolerance, rot_tolerance, threads
    s.budget_sweep, s.all_branches, s.csv_format, s.quiet = budget_sweep, all_branches, csv_format, quiet
    s.samples_in, s.samples_out = str(samples_in), str(samples_out)
    s.solvers = list(solvers or [])
    py_solvers = _python_solvers(solver, solver_name)
    if client is None:
        result = _bench.run_ik(s, py_solvers)
    else:
        if threads:
            raise ValueError("ik: thread scaling measures one machine; run it without a client")
        s.quiet = True
        n = samples
        if samples_in:
            with open(samples_in) as f:
                n = sum(1 for line in f if line.strip() and not line.startswith("#"))
        parts = _dask.ranges(n, shards or 4 * _dask.workers(client))
        args = []
        for i, (first, count) in enumerate(parts):
            shard = copy.copy(s)
            if i:
                shard.samples_out = ""
            args.append((shard, first, count, py_solvers))
        result = merge_ik(_dask.run_ordered(client, _dask.ik_shard, args))
    out = json.loads(_bench.ik_json(s, result))
    return (out, result) if return_result else out


def plan(robot, problems, srdf="", *, seeds=10, time_limit=1.0, resolution=0.01,
         planners="armkit", max_per_dir=0, no_peer=False, fcl_peer=False, quiet=True, client=None,
         shard_size=None, return_result=False):
    """plan-bench: every planner on every valid MotionBenchMaker problem of the folders
    `problems`, `seeds` runs each (run k of a problem seeded from k and the problem's name), each
    path re-checked at `resolution`; the OMPL RRTConnect peer beside them unless no_peer (the peer
    runs on wall-clock time, so only armkit's planners repeat exactly).

    client: a dask.distributed.Client; the problems are cut into consecutive shards of
    `shard_size` (default: the list cut into eight pieces per worker thread) planned on its
    workers, each worker loading the robot once. `wall_s` is then the driver's wall time.

    Returns the JSON of plan-bench as a dict; with return_result, (dict, PlanBenchResult).
    """
    s = PlanBenchSettings()
    s.robot, s.srdf = str(robot), str(srdf)
    s.problems = [str(p) for p in ([problems] if isinstance(problems, str) else problems)]
    s.seeds, s.time_limit, s.resolution, s.planners = seeds, time_limit, resolution, planners
    s.max_per_dir, s.no_peer, s.fcl_peer, s.quiet = max_per_dir, no_peer, fcl_peer, quiet
    if client is None:
        result = _bench.run_plan(s)
    else:
        t0 = time.perf_counter()
        s.quiet = True
        found = find_problems(s.problems, s.max_per_dir)
        if not found:
            raise ValueError("plan: no problems in " + ", ".join(s.problems))
        size = shard_size or max(1, -(-len(found) // (8 * _dask.workers(client))))
        chunks = [(s, found[i:i + size]) for i in range(0, len(found), size)]
        result = merge_plan(_dask.run_ordered(client, _dask.plan_shard, chunks))
        result.wall_s = time.perf_counter() - t0
    out = json.loads(_bench.plan_json(s, result))
    return (out, result) if return_result else out


def same_runs(a, b, timing=False):
    """True when two PlanBenchResults hold the same runs in the same order (problem, seed,
    status, re-check, length, checks, exact tests, waypoints), and with `timing` the same times."""
    ra, rb = a.runs, b.runs
    if ra.keys() != rb.keys():
        return False
    keep = range(12) if timing else (0, 1, 2, 3, 8, 9, 10, 11)
    return all([tuple(r[i] for i in keep) for r in ra[k]] == [tuple(r[i] for i in keep) for r in rb[k]]
               for k in ra)
