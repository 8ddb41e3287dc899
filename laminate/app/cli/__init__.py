"""The ``laminate`` command line. One module per command, each registering on
:data:`laminate.app.cli.app.app`; this package only imports them so the commands exist.

Every command turns a :class:`~laminate.design.errors.DesignError` into a message naming the file,
field and line, and exit code 2, without a traceback; a usage error likewise, in one line
(:mod:`laminate.app.cli.usage`). Reports go to stdout, errors and warnings to stderr
(:func:`laminate.app.cli.common.report_console`). Command modules import their heavy
dependencies inside the command, so ``laminate --help`` stays fast.
"""

from __future__ import annotations

import gc
import os

# One BLAS thread unless the user says otherwise, set before anything imports numpy: laminate's
# matrices are 3 x 3 to a few hundred wide, which OpenBLAS multiplies on one thread anyway, and its
# pool of spinning threads costs 0.03-0.05 s of CPU per command on a 2-core machine.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from laminate.app.cli import (  # noqa: F401  (register)
    build,
    check,
    design_joint,
    emulate,
    experiment,
    identify,
    reproduce,
    run,
    schema,
    serve,
    simulate,
    synthesize,
    view,
)
from laminate.app.cli.app import app

__all__ = ["app", "main"]


def main() -> None:
    """The ``laminate`` console script and ``python -m laminate``: run the typer app, which ends
    the process. Before it ends, every object is moved out of the cycle collector's reach
    (``gc.freeze``): the interpreter's final collection and module teardown would otherwise walk
    everything numpy, pydantic, ezdxf and pinocchio made, ~0.1 s of a 3-DOF build's exit for
    nothing (nothing runs after it)."""
    try:
        app(prog_name="laminate")
    finally:
        gc.freeze()
