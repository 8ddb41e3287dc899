"""``laminate serve``: the studio, a live page of one design that follows its file
(:mod:`laminate.app.studio`). The Build button writes the build folder under the rules of
``laminate build -o`` (:mod:`laminate.app.cli.output`)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from laminate.app.cli.app import app
from laminate.app.cli.options import FORCE_HELP, output_help

if TYPE_CHECKING:
    from laminate.app.pipeline import BuildContext
    from laminate.app.studio.state import Studio

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8600


def folder_builder(output: Path | None, force: bool) -> Callable[[BuildContext], str]:
    """The Build button's writer: the whole build of a context into ``output`` (default
    ``out/<design name>``), refused as ``laminate build -o`` refuses (the refusal's message kept)."""
    from laminate.app.studio.state import BuildRefused

    def build_into(context: BuildContext) -> str:
        from laminate.app.cli.common import console
        from laminate.app.cli.output import output_folder
        from laminate.app.pipeline import write_outputs

        failed = [r.rule for r in context.rule_results if r.status == "fail"]
        if failed:  # as `laminate build` without --allow-drc-errors
            raise BuildRefused(f"{len(failed)} design rule(s) fail ({', '.join(failed)}); nothing written")
        target = output if output is not None else Path("out") / context.laminate.design.name
        refused = False
        with console.capture() as refusal:
            try:
                with output_folder(target, "build", force) as tmp:
                    write_outputs(context, tmp)
            except typer.Exit:
                refused = True
        if refused:
            raise BuildRefused(" ".join(refusal.get().split()).removeprefix("error: "))
        return str(target)

    return build_into


def start_studio(studio: Studio, host: str, port: int, open_browser: bool, seconds: float | None, label: str) -> None:
    """Bind, print the URL on stdout (a warning on stderr when not on loopback), serve until Ctrl-C."""
    import webbrowser

    from laminate.app.cli.common import console, fail
    from laminate.app.studio.server import bind, is_loopback, run, url_of

    if not is_loopback(host):
        console.print(f"[yellow]warning:[/] serving on {host}: anyone who can reach this machine on that address can "
                      "see the design and run its simulations and builds; the default, 127.0.0.1, is this machine only",
                      highlight=False)
    try:
        sock = bind(host, port)
    except OSError as err:
        raise fail(f"--host {host} --port {port}: cannot listen there ({err.strerror or err})") from None
    url = url_of(sock)
    typer.echo(f"{label}: {url}")
    if open_browser:
        webbrowser.open(url, new=2)
    run(studio, sock, seconds)


@app.command()
def serve(
    design_file: Path = typer.Argument(..., metavar="DESIGN", help="design YAML file"),
    host: str = typer.Option(DEFAULT_HOST, "--host", help="address to listen on (another than 127.0.0.1 prints a warning)"),
    port: int = typer.Option(DEFAULT_PORT, "--port", min=0, max=65535, help="port to listen on (0: any free port)"),
    open_browser: bool = typer.Option(False, "--open", help="open the page in the default browser"),
    output: Path | None = typer.Option(None, "-o", "--output", metavar="DIR",
                                       help="the Build button's " + output_help("build", "out/<design name>")),
    force: bool = typer.Option(False, "--force", help="the Build button: " + FORCE_HELP),
    seconds: float | None = typer.Option(None, "--seconds", min=0.0, help="stop after this many seconds (default: Ctrl-C)"),
) -> None:
    """Serve a live page of the design that updates on every save: layers, design rules, joints, 3-D model, simulation."""
    from laminate.app.cli.common import design_errors
    from laminate.app.studio.state import Studio
    from laminate.design.yamlio import read_design_text

    with design_errors():
        read_design_text(design_file)  # a missing or unreadable file is an error now; a bad design shows in the page
    import gc

    studio = Studio(design_file, folder_builder(output, force))
    studio.refresh()
    # What the imports and the first build made lives as long as the server: out of the cycle
    # collector's reach, each later collection walks only what a rebuild makes.
    gc.freeze()
    start_studio(studio, host, port, open_browser, seconds, "studio")
