from typing import Any, Callable, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

IkSolverFn = Callable[[npt.NDArray[np.float64], npt.NDArray[np.float64]], Optional[npt.ArrayLike]]

class IkBenchSettings:
    urdf: str
    base: str
    tip: str
    samples: int
    budget_ms: float
    seed_mode: str
    solvers: list[str]
    samples_in: str
    samples_out: str
    seed: int
    tolerance: float
    rot_tolerance: float
    threads: int
    budget_sweep: bool
    all_branches: bool
    quiet: bool
    csv_format: str

class IkBenchResult:
    samples: int
    solvers: list[str]
    solved: dict[str, int]

class PlanBenchSettings:
    robot: str
    srdf: str
    problems: list[str]
    seeds: int
    time_limit: float
    resolution: float
    planners: str
    max_per_dir: int
    no_peer: bool
    fcl_peer: bool
    quiet: bool

class PlanBenchResult:
    problems: int
    valid: int
    wall_s: float
    runs: dict[str, list[tuple[Any, ...]]]

class ProblemFiles:
    family: str
    name: str
    scene: str
    request: str

def find_problems(dirs: Sequence[str], max_per_dir: int = 0) -> list[ProblemFiles]: ...
def merge_ik(shards: Sequence[IkBenchResult]) -> IkBenchResult: ...
def merge_plan(shards: Sequence[PlanBenchResult]) -> PlanBenchResult: ...

def ik(robot: str, base: str = "", tip: str = "",
       solver: Union[None, IkSolverFn, dict[str, IkSolverFn]] = None, *,
       solver_name: Optional[str] = None, solvers: Optional[Sequence[str]] = None,
       samples: int = 10000, budget_ms: float = 5.0, seed_mode: str = "nominal", seed: int = 42,
       tolerance: float = 1e-5, rot_tolerance: float = -1.0, threads: int = 0,
       budget_sweep: bool = False, all_branches: bool = False, samples_in: str = "",
       samples_out: str = "", csv_format: str = "summary", quiet: bool = True,
       client: Any = None, shards: Optional[int] = None, return_result: bool = False) -> Any: ...
def plan(robot: str, problems: Union[str, Sequence[str]], srdf: str = "", *, seeds: int = 10,
         time_limit: float = 1.0, resolution: float = 0.01, planners: str = "armkit",
         max_per_dir: int = 0, no_peer: bool = False, fcl_peer: bool = False, quiet: bool = True,
         client: Any = None, shard_size: Optional[int] = None, return_result: bool = False) -> Any: ...
def same_runs(a: PlanBenchResult, b: PlanBenchResult, timing: bool = False) -> bool: ...
def collision(robot: str, problems: Sequence[str], srdf: str = "", samples: int = 20000,
              max_per_dir: int = 10) -> dict[str, Any]: ...
def traj(paths: Sequence[str] = ..., smoke: bool = False, grid_points: int = 2001,
         repeats: int = 3, per_path: bool = False) -> dict[str, Any]: ...
def control(payload: float = 0.85, trials: int = 20, quick: bool = False) -> dict[str, Any]: ...
def link(hil: bool = True, elf: str = "", port: str = "", baud: int = 1000000,
         frames: int = 100000, corrupt: float = 0.01, quick: bool = False) -> dict[str, Any]: ...
