"""Runs one pytest file for CTest: prints "skipped: <why>" (CTest's skip marker) and exits 0 when
numpy, pytest or the armkit module cannot be imported, else exits with pytest's status."""

import sys

for name in ("numpy", "pytest", "armkit"):
    try:
        __import__(name)
    except ImportError as e:
        print(f"skipped: cannot import {name} ({e})")
        sys.exit(0)

import pytest  # noqa: E402

sys.exit(pytest.main(["-q", "-rs", "-p", "no:cacheprovider", *sys.argv[1:]]))
