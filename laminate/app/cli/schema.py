"""``laminate schema``: write the JSON Schema of the design file for editors."""

from __future__ import annotations

from pathlib import Path

import typer

from laminate.app.cli.app import app

DEFAULT_SCHEMA_PATH = Path("designs/schema.json")
SCHEMA_TITLE = "laminate design"
"""The schema's ``title``: a file with it is a previous schema, which ``laminate schema`` replaces."""


def schema_text() -> str:
    """The schema as committed: sorted keys, two-space indent, trailing newline."""
    import json

    from laminate.design.spec import design_json_schema

    return json.dumps(design_json_schema(), indent=2, sort_keys=True) + "\n"


def _is_previous_schema(path: Path) -> bool:
    import json

    try:
        document = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return False
    return isinstance(document, dict) and document.get("title") == SCHEMA_TITLE


@app.command()
def schema(
    output: Path = typer.Option(DEFAULT_SCHEMA_PATH, "-o", "--output", metavar="FILE",
                                help="where to write the schema: a new file or a previous schema to replace"),
) -> None:
    """Write the JSON Schema of the design file (default designs/schema.json).

    An existing file is replaced only if it is a schema laminate wrote; anything else is refused.
    """
    import os
    import tempfile

    from rich.markup import escape

    from laminate.app.cli.common import fail, report_console

    if output.is_dir():
        raise fail(f"{output} is a folder; give the schema's file name, e.g. {output / 'schema.json'}")
    if (output.exists() or output.is_symlink()) and not _is_previous_schema(output):
        raise fail(f"{output} exists and is not a schema laminate wrote; not overwritten (choose another name)")
    text = schema_text()
    try:
        output.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{output.name}.", dir=output.parent)
    except OSError as err:
        raise fail(f"cannot write {output}: {err.strerror or err}") from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, output)
    except BaseException as err:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(err, OSError):
            raise fail(f"cannot write {output}: {err.strerror or err}") from None
        raise
    report_console().print(f"wrote {escape(str(output))}", highlight=False)
