"""The ``laminate`` command line. One module per command; this file only assembles them.

Every command turns a :class:`~laminate.errors.DesignError` into a message naming the file,
field and line, and exit code 2, without a traceback.
"""

from __future__ import annotations

import typer

app = typer.Typer(
    name="laminate",
    help="Pouch-motor laminate linkages: YAML design -> cut files, robot model, simulation.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

# Each command module registers itself on `app` when imported.
from laminate.cli import build, check, design_joint, reproduce, schema, simulate, view  # noqa: E402,F401


def main() -> None:
    app()
