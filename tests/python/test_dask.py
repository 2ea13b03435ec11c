"""The Dask scale-out: plan-bench and ik-bench sharded over a LocalCluster of two worker processes
give the one-process results for the same seeds; collision-bench. Needs the shared data
(ARMKIT_SHARED_DIR)."""

import os
import pathlib

import pytest

distributed = pytest.importorskip("distributed", reason="skipped: dask.distributed not installed")

import armkit  # noqa: E402

SHARED = pathlib.Path(os.environ.get("ARMKIT_SHARED_DIR", "../shared"))
UR5 = SHARED / "robots/vamp_ur5"
PROBLEMS = SHARED / "problems/mbm/ur5"
if not (UR5 / "ur5.urdf").exists() or not PROBLEMS.is_dir():
    pytest.skip(f"skipped: {UR5} or {PROBLEMS} not found", allow_module_level=True)


@pytest.fixture(scope="module")
def client():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as c:
        yield c


def deterministic(stats):
    keys = ("planner", "runs", "success_rate", "mean_path_length", "exact_tests_per_check",
            "recheck_failures", "statuses")
    return {k: stats[k] for k in keys}


def test_plan_bench_on_two_workers_equals_one_process(client):
    kw = dict(srdf=str(UR5 / "ur5.srdf"), seeds=2, no_peer=True, max_per_dir=6)
    folders = sorted(str(p) for p in PROBLEMS.iterdir())
    one, r1 = armkit.bench.plan(str(UR5 / "ur5.urdf"), folders, return_result=True, **kw)
    two, r2 = armkit.bench.plan(str(UR5 / "ur5.urdf"), folders, client=client, shard_size=4,
                                return_result=True, **kw)
    assert armkit.bench.same_runs(r1, r2)
    assert one["valid_problems"] == two["valid_problems"] == 18
    assert one["invalid"] == two["invalid"] and one["families"] == two["families"]
    assert [deterministic(s) for s in one["results"]] == [deterministic(s) for s in two["results"]]
    for family in one["per_family"]:
        assert deterministic(one["per_family"][family]["armkit"]) == \
            deterministic(two["per_family"][family]["armkit"])


def test_ik_bench_on_two_workers_equals_one_process(client):
    chain = armkit.load_robot("mega6").chain()

    def first_seed_fk_check(target, seed):  # a Python solver, pickled to the workers
        return seed if abs(armkit.pose_error(target, chain.fk(seed))).max() < 1e-9 else None

    kw = dict(solvers=["armkit"], solver=first_seed_fk_check, samples=300, seed_mode="random")
    one = armkit.bench.ik("mega6", **kw)
    two = armkit.bench.ik("mega6", client=client, shards=5, **kw)
    keep = ("solver", "solve_rate", "wrong", "mean_attempts", "mean_iterations", "deterministic")
    assert [{k: r[k] for k in keep} for r in one["results"]] == [{k: r[k] for k in keep} for r in two["results"]]
    assert one["samples"] == two["samples"] == 300


def test_collision_bench_returns_its_json():
    d = armkit.bench.collision(str(UR5 / "ur5.urdf"), [str(PROBLEMS / "box_ur5")], srdf=str(UR5 / "ur5.srdf"),
                               samples=200, max_per_dir=1)
    assert d["problems"] == 1 and d["samples"] == 200 and d["disagreements"] == 0
    assert [r["checker"] for r in d["results"]] == ["armkit", "fcl_broadphase", "fcl_all_pairs"]
