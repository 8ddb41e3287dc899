"""How every generated file says how it was made (tool, version, design and its hash)."""

from __future__ import annotations

from laminate import __version__
from laminate.design.spec import Design


def stamp(design: Design) -> dict[str, str]:
    """The tool, its version, the design and the sha256 of its file, for every output's header."""
    return {
        "generator": f"laminate {__version__}",
        "design": design.name,
        "design_sha256": design.content_hash,
        "command": f"laminate build <{design.name}.yaml>",
    }


def stamp_line(design: Design) -> str:
    s = stamp(design)
    return f"made by {s['generator']} from design {s['design']} (sha256 {s['design_sha256'][:16]})"
