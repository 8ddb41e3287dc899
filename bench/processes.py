"""What the benches that time whole ``laminate`` processes share: the environment they run in.

Imported by ``bench/build.py`` and ``bench/cli.py`` (a script's own folder is on ``sys.path``).
"""

from __future__ import annotations

import os
from pathlib import Path


def bytecode_env(cache: Path | None) -> dict[str, str]:
    """The environment for timed processes: Python's bytecode cached in ``cache``, as an installed
    laminate runs (pip writes the .pyc files; this machine sets PYTHONDONTWRITEBYTECODE, which
    would recompile every project module on every run); ``None``: as this shell has it."""
    env = dict(os.environ)
    if cache is not None:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = str(cache)
    return env
