"""What a layout stage found too small, as records: every joint and link that does not fit, at once.

A stage that finds a joint's pouch group longer than its links leave along the axis (the lane
plan) or a channel closer to the part's edge than its bond (the routes) does not stop there: it
measures every joint (every channel), keeps a :class:`Shortfall` for each that does not fit and
raises one :class:`LayoutError` carrying them all, with the geometry it had got to (the joint
regions: the links' outlines and each failing joint's region, for a picture of the failure).

The stages only measure. What to change in the file, and by how much (:class:`Fix`), is found
above them by :mod:`laminate.whatif.shortfall`, which re-runs the stages on changed copies of the design.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Literal

from shapely.geometry import LineString, Polygon

from laminate.design.errors import DesignError, Problem, round_up
from laminate.design.yamlio import FieldPath, format_loc
from laminate.layout.base.frames import Vec
from laminate.layout.base.joint_sizes import group_mm, group_parts
from laminate.layout.regions.joint_regions import JointRegions

# Outline vertices within this of a line bounding a joint's free span bind it, mm.
BINDING_TOL_MM = 1e-6


Value = float | tuple[float, float] | tuple[str, ...]
"""a number, a point ``[x, y]`` (mm) or a list of names"""


@dataclass(frozen=True)
class Fix:
    """One change to the design file that makes a shortfall go: write each value at its field."""

    note: str
    """what the change is, for a person: ``link 'base' 1.50 mm wider``"""
    changes: tuple[tuple[FieldPath, Value], ...]
    """(field path, value) pairs"""

    def text(self) -> str:
        if not self.changes:
            return self.note
        return f"{self.note} (" + ", ".join(f"{format_loc(f)}: {value_text(v)}" for f, v in self.changes) + ")"

    def as_dict(self) -> dict[str, object]:
        return {"note": self.note, "changes": [
            {"field": format_loc(f), "path": list(f), "value": list(v) if isinstance(v, tuple) else v} for f, v in self.changes
        ]}


def value_text(value: Value) -> str:
    """A list as YAML's flow form, a number to the 0.01 mm the fixes are rounded to."""
    if isinstance(value, tuple):
        return "[" + ", ".join(v if isinstance(v, str) else _number(v) for v in value) + "]"
    return _number(value)


def _number(value: float) -> str:
    return f"{value:.2f}".rstrip("0").rstrip(".")


@dataclass(frozen=True)
class Shortfall:
    """One joint or channel that does not fit, as the stage that found it measured it."""

    kind: Literal["joint", "channel"]
    """``joint``: its pouch group is longer than the links leave along its axis; ``channel``: a
    channel to it comes closer to the part's edge than its bond"""
    joint: str
    links: tuple[str, ...]
    """the binding links: the joint's near and far links, or the link the channel leaves"""
    missing_mm: float
    """how much is missing, rounded up to 0.01 mm"""
    direction: Literal["along", "across"]
    """``along`` the joint's axis, or ``across`` the link (toward its edge)"""
    at_mm: Vec
    """where, in the fabrication plane"""
    message: str
    """the problem in words, without a fix"""
    field: FieldPath
    """the joint's field path in the design file"""
    marker: Polygon
    """what to mark on a picture: the joint's region, or where the channel leaves its bond"""
    lanes: int = 0
    """channels passing the joint beside its pouch"""
    outline_points: tuple[int, ...] = ()
    """outline form: the indices in ``linkage.outline.points_mm`` of the vertices that bound the
    joint's span along its axis"""
    hint: str = ""
    """what to do, in words, for when no fix is found"""
    fixes: tuple[Fix, ...] = ()
    """changes that each make it fit, best first (found by :mod:`laminate.whatif.shortfall`)"""

    def text(self) -> str:
        """The message with its fixes (or its hint), as one line."""
        if not self.fixes:
            return f"{self.message}; {self.hint}" if self.hint else self.message
        first, *rest = self.fixes
        head = f"{self.message}: make {first.text()}" if first.changes else f"{self.message}: {first.note}"
        return head + "".join(f"; or {f.text()}" for f in rest)

    def as_dict(self) -> dict[str, object]:
        return {
            "kind": self.kind, "joint": self.joint, "links": list(self.links), "missing_mm": self.missing_mm,
            "direction": self.direction, "at_mm": [round(self.at_mm[0], 3), round(self.at_mm[1], 3)],
            "field": format_loc(self.field), "lanes": self.lanes,
            "outline_points": [format_loc(("linkage", "outline", "points_mm", i)) for i in self.outline_points],
            "message": self.message, "fixes": [f.as_dict() for f in self.fixes],
        }


class LayoutError(DesignError):
    """Every shortfall a layout stage found, one problem each, with the regions it had built;
    once explained (:func:`laminate.whatif.shortfall.explained`), every change that fixes them all."""

    def __init__(self, shortfalls: tuple[Shortfall, ...], regions: JointRegions,
                 fix_all: tuple[tuple[FieldPath, Value], ...] = (), fix_all_fits: bool = False):
        design = regions.design
        self.shortfalls = shortfalls
        self.regions = regions
        self.fix_all = fix_all
        """every change at once, (field path, value) in the order made"""
        self.fix_all_fits = fix_all_fits
        """whether the layout was rebuilt with ``fix_all`` made and fits"""
        super().__init__([_problem(regions, s) for s in shortfalls], design.source_file)

    def with_fixes(self, fixes: dict[int, tuple[Fix, ...]], fix_all: tuple[tuple[FieldPath, Value], ...] = (),
                   fits: bool = False) -> LayoutError:
        """The same error with ``fixes[i]`` attached to the i-th shortfall, and the changes fixing all."""
        shortfalls = tuple(replace(s, fixes=fixes.get(i, s.fixes)) for i, s in enumerate(self.shortfalls))
        return LayoutError(shortfalls, self.regions, fix_all, fits)


def _problem(regions: JointRegions, shortfall: Shortfall) -> Problem:
    return regions.design.problem(shortfall.text(), shortfall.field)


def too_narrow(regions: JointRegions, name: str, span: tuple[float, float], lanes: tuple[str, ...]) -> Shortfall:
    """The shortfall of a joint whose pouch group does not fit beside its lanes (``span``: the
    widest free stretch along its axis, mm)."""
    design = regions.design
    region = regions.regions[name]
    frame = region.frame
    spec = frame.joint.spec
    channels = design.channels
    group = group_mm(design, spec)
    have = max(span[1] - span[0], 0.0)
    missing = round_up(group - have)
    lane_text = (
        f"the {len(lanes)} channel(s) passing to {', '.join(lanes)} "
        f"({channels.width_mm:g} mm wide, {channels.min_bond_mm:g} mm bonds) and the edge bonds"
        if lanes else "the edge bonds"
    )
    lo, hi = region.s_range
    at = frame.to_plane((lo + hi) / 2.0, 0.0)
    message = (
        f"joint {name!r} is too narrow: its pouch group needs {group:.2f} mm along the axis "
        f"({group_parts(design, spec)}) but links {frame.near!r} and {frame.far!r} give "
        f"{max(hi - lo, 0):.2f} mm within {region.half_length_mm:.2f} mm of the axis at ({at[0]:.1f}, {at[1]:.1f}) mm, "
        f"of which {lane_text} leave {have:.2f} mm; {missing:.2f} mm missing along the axis"
    )
    points = binding_points(regions, name)
    if points:
        message += " (the outline's points_mm " + ", ".join(f"[{i}]" for i in points) + " bound it)"
    return Shortfall("joint", name, (frame.near, frame.far), missing, "along", at, message, design.joint_field(name),
                     region.region, len(lanes), points)


def binding_points(regions: JointRegions, name: str, ends: tuple[float, ...] | None = None) -> tuple[int, ...]:
    """Outline form: the vertices of ``points_mm`` on the outline's edges that end the joint's
    span along its axis (the edges that cut the lines across the region at its ends, or at the
    ``s`` values ``ends``, mm)."""
    outline = regions.design.linkage.outline
    if outline is None:
        return ()
    region = regions.regions[name]
    frame = region.frame
    h = region.half_length_mm
    across = [frame.rect(s - BINDING_TOL_MM, s + BINDING_TOL_MM, -h, h) for s in (region.s_range if ends is None else ends)]
    points = [tuple(p) for p in outline.points_mm]
    found: set[int] = set()
    for i, a in enumerate(points):
        j = (i + 1) % len(points)
        if any(LineString([a, points[j]]).distance(box) <= BINDING_TOL_MM for box in across):
            found.update((i, j))
    return tuple(sorted(found))
