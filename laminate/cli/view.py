"""``laminate view``: show a design's robot in a live meshcat viewer, sweeping each joint in turn.

The viewer's server listens on 127.0.0.1 only; open the printed URL in a browser on this machine
(or forward the port over ssh). Stop with Ctrl-C, or give ``--seconds``.
"""

from __future__ import annotations

from pathlib import Path

import typer

from laminate.cli.app import app

# Live animation frame rate, frames/s: smooth in a browser, light on the server.
LIVE_FPS = 30.0
# One joint's sweep, 0 -> upper -> lower -> 0, s (as in the standalone viewer).
LIVE_SWEEP_SECONDS = 3.0


@app.command()
def view(
    design_file: Path = typer.Argument(..., metavar="DESIGN", help="design YAML file"),
    seconds: float | None = typer.Option(
        None, "--seconds", min=0.0, help="stop after this many seconds (default: run until Ctrl-C)"
    ),
    open_browser: bool = typer.Option(False, "--open", help="open the viewer in the default browser"),
) -> None:
    """Serve a live 3-D view of the design on 127.0.0.1, animating each joint through its range."""
    import time
    import webbrowser

    from laminate.cli.common import console, design_errors
    from laminate.shortfall import build_explained
    from laminate.spec import load_design

    with design_errors():
        design = load_design(design_file)
        laminate = build_explained(design)
        from kinematics.robot.chain import build_chain

        chain = build_chain(laminate)
    from kinematics.view.viewer import LiveViewer, sweep_at

    with LiveViewer(laminate, chain) as viewer:
        typer.echo(f"viewer: {viewer.url}", nl=True)
        console.print(
            f"[bold]{design.name}[/]: sweeping {chain.nq} joint(s) in turn; "
            + ("Ctrl-C to stop" if seconds is None else f"stopping after {seconds:g} s"),
            highlight=False,
        )
        if open_browser:
            webbrowser.open(viewer.url, new=2)
        start = time.monotonic()
        try:
            while seconds is None or time.monotonic() - start < seconds:
                viewer.show(sweep_at(chain, (time.monotonic() - start) / LIVE_SWEEP_SECONDS))
                time.sleep(1.0 / LIVE_FPS)
        except KeyboardInterrupt:
            console.print("stopped")

