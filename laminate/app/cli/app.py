"""The ``laminate`` typer application, on which every command module registers its command.

It lives in its own module so that command modules import it, not the :mod:`laminate.app.cli`
package (which imports them): no import cycle, and no package-level state shared between them.
"""

from __future__ import annotations

import typer

from laminate.app.cli.usage import UsageErrorsGroup

app = typer.Typer(
    cls=UsageErrorsGroup,  # usage errors on one line, like design errors
    suggest_commands=False,  # the group suggests its own
    name="laminate",
    help="Pouch-motor laminate linkages: YAML design -> cut files, robot model, simulation.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
