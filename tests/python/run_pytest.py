"""Runs pytest files for CTest: prints "skipped: <why>" (CTest's skip marker) and exits 0 when
numpy, pytest or the armkit module cannot be imported, else exits with pytest's status. The
guard keeps worker processes that multiprocessing spawns (Dask's LocalCluster) from running it."""

import sys


def main():
    for name in ("numpy", "pytest", "armkit"):
        try:
            __import__(name)
        except ImportError as e:
            print(f"skipped: cannot import {name} ({e})")
            return 0
    import pytest

    return pytest.main(["-q", "-rs", "-p", "no:cacheprovider", *sys.argv[1:]])


if __name__ == "__main__":
    sys.exit(main())
