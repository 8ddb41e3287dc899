"""Helpers shared by the command modules: the error console, the report console, exit code 2 for
bad input, and the batch commands' garbage-collector setting."""

from __future__ import annotations

import contextlib
import gc
from collections.abc import Iterator

import typer
from rich.console import Console

console = Console(stderr=True)
"""Errors, warnings and progress: stderr."""

EXIT_BAD_INPUT = 2

PIPE_WIDTH = 10_000
"""Columns a report is laid out in when it does not go to a terminal (a pipe, a file): wider than
any table, so none is cut (rich would take 80)."""


def report_console(width: int | None = None, stderr: bool = False) -> Console:
    """Where a command's human report goes: stdout, so ``laminate check d.yaml | less`` shows it
    (``stderr`` where ``--json`` or ``--yaml`` has stdout). ``width`` columns wide when given, else
    the terminal's; not to a terminal, wide enough that no table is cut."""
    out = Console(stderr=stderr, width=width)
    if width is None and not out.is_terminal:
        out = Console(stderr=stderr, width=PIPE_WIDTH)
    return out


def fail(message: str) -> typer.Exit:
    """Print ``message`` (plain text, never markup: it may hold any file name) as an error on one
    line per problem, and return the exit to raise (code 2)."""
    from rich.markup import escape

    console.print(f"[bold red]error:[/] {escape(message)}", highlight=False, soft_wrap=True)
    return typer.Exit(EXIT_BAD_INPUT)


@contextlib.contextmanager
def design_errors() -> Iterator[None]:
    """Turn design problems into exit code 2 with a located message and no traceback."""
    from laminate.design.errors import DesignError

    try:
        yield
    except DesignError as err:
        raise fail(err.render()) from None


@contextlib.contextmanager
def without_cycle_collection() -> Iterator[None]:
    """Run a short batch command (``build``, ``check``) with Python's cyclic garbage collector
    off, on again after it. Reference counting still frees everything the commands make (they
    make few reference cycles); what the collector would do is walk the hundreds of thousands
    of objects numpy, pydantic, shapely, ezdxf and pinocchio create on import, again and again:
    0.15 s of a 3-DOF build, 0.75 s of a 100-joint one, for 2-15 MB more peak memory
    (``bench/build.py``)."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()
