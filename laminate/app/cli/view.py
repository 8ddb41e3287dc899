"""``laminate view``: the design's 3-D model in a live page, a slider per joint, sweeping each
joint in turn until a slider is moved; the page follows the file on save.

It is the studio's page (:mod:`laminate.app.studio`) with the 3-D panel only. The server
listens on 127.0.0.1 unless ``--host`` says otherwise (with a warning); open the printed URL in a
browser (or forward the port over ssh). Stop with Ctrl-C, or give ``--seconds``.
"""

from __future__ import annotations

from pathlib import Path

import typer

from laminate.app.cli.app import app

DEFAULT_PORT = 7000
"""meshcat's own first port, which ``laminate view`` used before it had ``--port``."""


@app.command()
def view(
    design_file: Path = typer.Argument(..., metavar="DESIGN", help="design YAML file"),
    seconds: float | None = typer.Option(
        None, "--seconds", min=0.0, help="stop after this many seconds (default: run until Ctrl-C)"
    ),
    host: str = typer.Option("127.0.0.1", "--host", help="address to listen on (another than 127.0.0.1 prints a warning)"),
    port: int = typer.Option(DEFAULT_PORT, "--port", min=0, max=65535, help="port to listen on (0: any free port)"),
    open_browser: bool = typer.Option(False, "--open", help="open the viewer in the default browser"),
) -> None:
    """Serve a live 3-D view of the design with a slider per joint, sweeping each joint through its range."""
    from laminate.app.cli.common import fail
    from laminate.app.cli.serve import start_studio
    from laminate.app.studio.state import Studio

    studio = Studio(design_file, mode="view")
    studio.refresh()
    if studio.failure is not None:  # the command refuses a bad design, as before; the page follows later saves
        raise fail("\n".join(p["text"] for p in studio.failure["problems"]))
    start_studio(studio, host, port, open_browser, seconds, "viewer")
