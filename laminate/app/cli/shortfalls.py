"""How ``check`` and ``build`` report a layout that does not fit: every shortfall with its fixes,
as lines, as JSON (``check --json``) and as a picture (``check --preview``, ``build
--allow-drc-errors``)."""

from __future__ import annotations

import contextlib
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from laminate.design.yamlio import format_loc
from laminate.layout.lanes.shortfalls import LayoutError, value_text
from laminate.whatif.shortfall import all_fixes


def fix_all_text(error: LayoutError) -> str:
    """The line after the shortfalls: how many, and every first fix at once."""
    changes = all_fixes(error)
    head = f"{error.file}: {len(error.shortfalls)} layout shortfall(s)"
    if not changes:
        return head
    head += "; to fix them all at once, set " + ", ".join(f"{format_loc(f)}: {value_text(v)}" for f, v in changes)
    return head if error.fix_all_fits else head + " (the layout still does not fit with them: check again after)"


def failure_report(error: LayoutError) -> dict[str, Any]:
    """``check --json`` of a layout that does not fit."""
    design = error.regions.design
    return {
        "ok": False,
        "design": design.name,
        "file": design.source_file,
        "content_sha256": design.content_hash,
        "shortfalls": [{**s.as_dict(), "line": p.line} for s, p in zip(error.shortfalls, error.problems, strict=True)],
        "fix_all": [{"field": format_loc(f), "path": list(f), "value": list(v) if isinstance(v, tuple) else v}
                    for f, v in all_fixes(error)],
        "fix_all_fits": error.fix_all_fits,
        "errors": [p.render(error.file) for p in error.problems],
    }


def write_svg(path: Path, svg: str) -> None:
    """Write ``svg`` to ``path`` (a file a user named: exit 2 if it cannot be)."""
    from laminate.app.cli.common import fail

    try:
        path.write_text(svg, encoding="utf-8")
    except OSError as err:
        raise fail(f"cannot write the preview {path}: {err.strerror}") from None


@contextlib.contextmanager
def layout_failures(as_json: bool = False, preview: Path | None = None) -> Iterator[None]:
    """Report a LayoutError: its JSON on stdout (``as_json``), its picture in ``preview``, then
    every shortfall with its fixes and the line fixing them all as errors (exit 2)."""
    from laminate.app.cli.common import fail

    try:
        yield
    except LayoutError as err:
        if preview is not None:
            from export.failure_preview import failure_canvas

            write_svg(preview, failure_canvas(err).svg())
        if as_json:
            import typer

            typer.echo(json.dumps(failure_report(err), indent=2, sort_keys=True))
        raise fail(err.render() + "\n" + fix_all_text(err)) from None
