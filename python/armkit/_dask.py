"""The benchmark shards that run on Dask workers, and how a run is cut into them.

Each shard is a plain function of picklable arguments (settings, a problem list or a query range)
returning a picklable result; the driver merges the shards' results in order with the C++ merge
(armkit::bench::merge_plan_bench, merge_ik_bench), so the merged result is the one-process run's.
"""

import functools

from . import _armkit

_bench = _armkit._bench


@functools.lru_cache(maxsize=8)
def _planning_robot(urdf, srdf):
    """The robot of the planning benchmarks, loaded once per worker process."""
    return _bench.load_planning_robot(urdf, srdf)


def plan_shard(settings, problems):
    """plan-bench on consecutive problems of the whole list, with the worker's cached robot."""
    robot = _planning_robot(settings.robot, settings.srdf)
    return _bench.run_plan_problems(settings, robot, problems)


def ik_shard(settings, first, count, solvers):
    """ik-bench on the queries [first, first + count) of the whole run."""
    return _bench.run_ik_range(settings, first, count, solvers)


def ranges(n, parts):
    """[(first, count)] cutting range(n) into `parts` consecutive pieces of near-equal size."""
    parts = max(1, min(parts, n))
    base, extra = divmod(n, parts)
    out, first = [], 0
    for i in range(parts):
        count = base + (1 if i < extra else 0)
        out.append((first, count))
        first += count
    return out


def workers(client):
    """The number of worker threads of a dask.distributed Client (at least 1)."""
    info = client.scheduler_info().get("workers", {})
    return max(1, sum(w.get("nthreads", 1) for w in info.values()))


def run_ordered(client, fn, argument_lists):
    """fn(*args) for each args on the client's workers; the results in the order given."""
    futures = [client.submit(fn, *args, pure=False) for args in argument_lists]
    return client.gather(futures)
