"""armkit: kinematics, inverse kinematics, collision checking, motion planning, trajectories,
pick-and-place tasks, simulated execution and benchmarks for robot arms, from Python.

Arrays are numpy float64 arrays. Poses are (4, 4) homogeneous matrices; every function that takes
a pose also takes a (7,) vector [x, y, z, qx, qy, qz, qw], and batched calls take (N, 4, 4) or
(N, 7) arrays. Configurations are (n,) vectors, batches (N, n) arrays; a C-ordered float64 array
is read in place (no copy). Calls that take longer than a few microseconds release the GIL, so
Python threads run them in parallel.

    import armkit
    robot = armkit.load_robot("mega6")
    chain = robot.chain()              # root link -> tool link
    X = chain.fk(chain.neutral())      # (4, 4)
    ik = armkit.IkSolver(chain, "armkit")
    r = ik.solve(X)                    # dict: status, solved, q, ...

The benchmarks are in armkit.bench; armkit.bench.plan and armkit.bench.ik run on a
dask.distributed Client when given one.
"""

from ._armkit import *  # noqa: F401,F403
from ._armkit import __version__  # noqa: F401
from . import bench  # noqa: F401

__all__ = [name for name in dir() if not name.startswith("_")]
