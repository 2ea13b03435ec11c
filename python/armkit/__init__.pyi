from . import bench as bench
from ._armkit import *  # noqa: F401,F403
from ._armkit import __version__ as __version__
