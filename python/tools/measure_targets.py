"""Measures the Python module's targets (docs/python.md): a single FK call's overhead, batched IK
from Python against the same solver in C++ in the same run, and the Dask speed-up of plan-bench.

    PYTHONPATH=build/python python3 python/tools/measure_targets.py [fk] [ik] [dask]
      [--shared DIR] [--repeats N] [--seeds N]

Runs alternate (Python, C++; one process, Dask) and medians are reported, as JSON on stdout.
"""

import argparse
import json
import os
import statistics
import sys
import tempfile
import time

import numpy as np

import armkit


def fk_overhead(repeats):
    chain = armkit.load_robot("mega6").chain()
    q = chain.neutral() + 0.1
    Q = np.tile(q, (100000, 1))
    single, batch = [], []
    for _ in range(repeats):
        n = 200000
        t = time.perf_counter()
        for _ in range(n):
            chain.fk(q)
        single.append((time.perf_counter() - t) / n * 1e6)
        t = time.perf_counter()
        chain.fk_batch(Q)
        batch.append((time.perf_counter() - t) / len(Q) * 1e6)
    s, b = statistics.median(single), statistics.median(batch)
    return {"fk_call_us": s, "fk_in_batch_us": b, "fk_overhead_us": s - b}


def ik_throughput(repeats, samples=10000, solver="armkit"):
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "samples.csv")
        kw = dict(solvers=[solver], samples=samples, seed=42, budget_ms=5.0, tolerance=1e-5)
        armkit.bench.ik("mega6", samples_out=path, **kw)
        q = np.loadtxt(path, delimiter=",", comments="#")
        chain = armkit.load_robot("mega6").chain()
        poses = chain.fk_batch(q)
        ik = armkit.IkSolver(chain, solver)
        settings = armkit.IkSettings(budget_s=0.005, tolerance=1e-5, seed=42)
        py_rate, cpp_rate, py_solved, cpp_solved = [], [], [], []
        for _ in range(repeats):
            t = time.perf_counter()
            r = ik.solve_batch(poses, settings=settings, threads=1)
            py_rate.append(samples / (time.perf_counter() - t))
            py_solved.append(float(r["solved"].mean()))
            row = armkit.bench.ik("mega6", samples_in=path, **kw)["results"][0]
            cpp_rate.append(1e3 / row["mean_ms"])
            cpp_solved.append(row["solve_rate"])
    p, c = statistics.median(py_rate), statistics.median(cpp_rate)
    return {"ik_solver": solver, "ik_poses": samples, "ik_python_per_s": p, "ik_cpp_per_s": c,
            "ik_python_vs_cpp": p / c, "ik_python_solve_rate": statistics.median(py_solved),
            "ik_cpp_solve_rate": statistics.median(cpp_solved)}


def dask_speedup(shared, repeats, seeds):
    from distributed import Client, LocalCluster

    ur5 = os.path.join(shared, "robots/vamp_ur5")
    root = os.path.join(shared, "problems/mbm/ur5")
    folders = sorted(os.path.join(root, f) for f in os.listdir(root))
    kw = dict(srdf=os.path.join(ur5, "ur5.srdf"), seeds=seeds, no_peer=True)
    one_s, two_s, one_cpu, makespan_cpu, same = [], [], [], [], True
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        for _ in range(repeats):
            t, c = time.perf_counter(), time.process_time()
            one, r1 = armkit.bench.plan(os.path.join(ur5, "ur5.urdf"), folders, return_result=True, **kw)
            one_s.append(time.perf_counter() - t)
            one_cpu.append(time.process_time() - c)
            # CPU seconds of each worker process during the sharded run: on a machine whose cores
            # are shared with other work, the busiest worker's CPU time is the run's length on
            # two free cores (the driver only waits).
            before = client.run(time.process_time)
            t = time.perf_counter()
            two, r2 = armkit.bench.plan(os.path.join(ur5, "ur5.urdf"), folders, client=client,
                                        return_result=True, **kw)
            two_s.append(time.perf_counter() - t)
            after = client.run(time.process_time)
            makespan_cpu.append(max(after[w] - before[w] for w in after))
            same = same and armkit.bench.same_runs(r1, r2)
    a, b = statistics.median(one_s), statistics.median(two_s)
    ca, cb = statistics.median(one_cpu), statistics.median(makespan_cpu)
    return {"dask_problems": one["problems"], "dask_seeds": seeds, "dask_one_process_s": a,
            "dask_two_workers_s": b, "dask_speedup": a / b, "dask_one_process_cpu_s": ca,
            "dask_busiest_worker_cpu_s": cb, "dask_speedup_cpu": ca / cb,
            "dask_identical_runs": same, "dask_success_rate": one["results"][0]["success_rate"],
            "load_average": os.getloadavg()[0]}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("what", nargs="*", default=["fk", "ik", "dask"])
    ap.add_argument("--shared", default=os.environ.get("ARMKIT_SHARED_DIR", "../shared"))
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seeds", type=int, default=10)
    a = ap.parse_args()
    out = {"armkit_version": armkit.__version__, "cores": os.cpu_count()}
    if "fk" in a.what:
        out.update(fk_overhead(a.repeats))
    if "ik" in a.what:
        out.update(ik_throughput(a.repeats))
    if "dask" in a.what:
        out.update(dask_speedup(a.shared, a.repeats, a.seeds))
    json.dump(out, sys.stdout, indent=2)
    print()


if __name__ == "__main__":
    main()
