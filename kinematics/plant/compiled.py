"""How kinematics compiles a kernel: numba's ``njit``, cached on disk.

Each equation is one kernel beside its model, and the compiled loops (the single-joint
simulator's control period, the chain's per-joint bank) call kernels of other modules. numba keys
a cached function by its own source file only, so a caller cached against an older kernel would
run stale code after the kernel changed. The cache folder is therefore named by the hash of every
kinematics source file (unless NUMBA_CACHE_DIR names one).
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import numba

if TYPE_CHECKING:
    from numba.core.dispatcher import Dispatcher

F = TypeVar("F", bound=Callable[..., Any])


PACKAGE_ROOT = Path(__file__).resolve().parents[1]


def source_keyed_cache_dir(root: Path = PACKAGE_ROOT) -> Path:
    """``$XDG_CACHE_HOME/laminate/numba-<hash of the sources under root>`` (default ``~/.cache``)."""
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "laminate" / f"numba-{digest.hexdigest()[:16]}"


if not os.environ.get("NUMBA_CACHE_DIR"):
    # numba.config defines its options at run time (globals().update), so mypy cannot see them
    numba.config.CACHE_DIR = str(source_keyed_cache_dir())  # type: ignore[attr-defined]


def kernel(function: F) -> Dispatcher[F]:
    """``function`` compiled by numba in nopython mode and cached. ``kernel.py_func`` is the same
    function interpreted: cheaper than a compiled call from Python one scalar at a time."""
    return numba.njit(cache=True)(function)
