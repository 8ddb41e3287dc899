"""How every generated file says how it was made (tool, version, design and its hash)."""

from __future__ import annotations

from laminate import __version__
from laminate.geometry import Laminate
from laminate.spec import Design


def stamp(laminate: Laminate) -> dict[str, str]:
    return design_stamp(laminate.design)


def design_stamp(design: Design) -> dict[str, str]:
    """The stamp of what ``design`` makes (a layout that fails has no laminate to stamp)."""
    return {
        "generator": f"laminate {__version__}",
        "design": design.name,
        "design_sha256": design.content_hash,
        "command": f"laminate build <{design.name}.yaml>",
    }


def stamp_line(laminate: Laminate) -> str:
    s = stamp(laminate)
    return f"made by {s['generator']} from design {s['design']} (sha256 {s['design_sha256'][:16]})"
