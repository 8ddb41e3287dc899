"""Branched chains: a chain with ``branches`` turned into the outline form the layout lays out.

A branch leaves a side of a link (its ``parent``) at ``at_mm`` along the parent's centre line, at
``heading_deg`` from square out of that side. Its stem, ``stem_mm`` long and ``width_mm`` wide,
is part of the parent's rigid piece; then come its links, each behind its joint, exactly as a
chain's ``links`` (heading changes and ``axis_deg`` the same way). ``mirror`` adds the copy
mirrored across the parent's centre line; ``repeat`` adds copies ``pitch_mm`` apart along it.

Every link is the quadrilateral between its two side lines and its two axis lines (a chain's
last link ends square; a stem starts on its parent's centre line, so the pieces overlap there
and unite cleanly). The outline is their union; each joint's axis line goes through its point
on the centre line; each link is named by a point inside its quadrilateral. The result is plain
outline-form data, validated as any outline, plus the map from each of its field paths to the
field of the file it came from, so every later error names the chain's own field and line.

The spec model of a branch is here too, generic over its links (the spec's chain links), and
the expansion works on the validated chain's plain data (``Chain.model_dump``): this module needs
nothing of the spec, which calls it from the linkage's validator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Generic, Literal, TypeVar

import shapely
from pydantic import Field, model_validator
from shapely.geometry import Polygon

from laminate.design.errors import LocatedProblems
from laminate.design.fields import NAME_PATTERN, Name
from laminate.design.stack import Strict
from laminate.design.yamlio import FieldPath

LinkT = TypeVar("LinkT")

Vec = tuple[float, float]
Quad = tuple[Vec, Vec, Vec, Vec]

# As laminate.linkage.MIN_AXIS_TO_LINK_DEG (the chain form's rule; the outline form has none):
# axes more oblique than this to a link make sliver links and gaps far wider than designed.
MIN_AXIS_TO_LINK_DEG = 20.0
# Overlap of two links' quadrilaterals below this is round-off, mm^2.
AREA_TOLERANCE_MM2 = 1e-6
# A branch's first joint axis crosses the branch at least this far beyond half its gap from the
# parent link: closer, the gap cut along its axis would run on into the parent at the corner where
# the branch leaves it, cutting off a sliver of the parent, mm.
PARENT_CLEARANCE_MM = 1.0
# Grid the union of the quadrilaterals is computed on, mm (as the layout's snap grid).
GRID_MM = 1e-9
CHAIN: FieldPath = ("linkage", "chain")
OUTLINE: FieldPath = ("linkage", "outline")


class Branch(Strict, Generic[LinkT]):
    """A sub-chain leaving a side of a link: a stem that is part of that link's rigid piece, then
    links each behind a joint as in ``links`` (turned into an outline by :mod:`laminate.design.branches`)."""

    parent: Name = Field(pattern=NAME_PATTERN, description="the link it leaves (of the chain or of an earlier branch)")
    side: Literal["left", "right"] = Field(description="side of the parent it leaves, looking along the parent")
    at_mm: float = Field(ge=0, le=2000, description="where its centre line crosses the parent's side, along the parent from "
                                                    "the parent's proximal end (the base's back edge or its joint's axis), mm")
    heading_deg: float = Field(default=0.0, ge=-60, le=60, description="its direction, degrees CCW from square out of the side")
    stem_mm: float = Field(gt=0, le=500, description="from the parent's side to the first joint's axis along the centre line "
                                                     "(the stem is part of the parent's rigid piece), mm")
    width_mm: float = Field(gt=0, le=2000, description="width of the stem, and the first link's default width, mm")
    links: tuple[LinkT, ...] = Field(min_length=1, description="its links, each behind its joint, as a chain's links")
    mirror: bool = Field(default=False, description="also a copy mirrored across the parent's centre line, on the other side; "
                                                    "its links and joints are named with mirror_suffix appended")
    mirror_suffix: str = Field(default="_m", pattern=r"^[A-Za-z0-9_\-]+$", description="appended to the mirror's names")
    repeat: int = Field(default=1, ge=1, le=16, description="copies along the parent, pitch_mm apart; copy k from 2 on has "
                                                            "its names ending in _k")
    pitch_mm: float = Field(default=0.0, ge=0, le=2000,
                            description="with repeat: between neighbouring copies along the parent, mm")

    @model_validator(mode="after")
    def _pitch_with_repeat(self) -> Branch[LinkT]:
        if self.repeat > 1 and self.pitch_mm <= 0:
            raise LocatedProblems([(f"repeat {self.repeat} needs pitch_mm > 0 (copies would lie on each other)", ("pitch_mm",))])
        return self


def source_loc(sources: dict[FieldPath, FieldPath], loc: FieldPath) -> FieldPath:
    """The field of the file that derived field path ``loc`` came from (its longest mapped
    prefix, the rest appended); ``loc`` itself when nothing maps it."""
    for cut in range(len(loc), 0, -1):
        if loc[:cut] in sources:
            return sources[loc[:cut]] + loc[cut:]
    return loc


def _unit(angle_rad: float) -> Vec:
    return (math.cos(angle_rad), math.sin(angle_rad))


def _along(point: Vec, direction: Vec, distance: float) -> Vec:
    return (point[0] + direction[0] * distance, point[1] + direction[1] * distance)


def _meet(point: Vec, direction: Vec, through: Vec, axis: Vec) -> Vec:
    """Where the line through ``point`` along ``direction`` crosses the line through ``through``
    along ``axis`` (never parallel: axes are at least 20 degrees from their links)."""
    det = direction[0] * axis[1] - direction[1] * axis[0]
    dx, dy = through[0] - point[0], through[1] - point[1]
    return _along(point, direction, (dx * axis[1] - dy * axis[0]) / det)


@dataclass(frozen=True)
class _Link:
    """One link's centre line: from ``start`` (its proximal axis point) along ``heading``."""

    name: str
    start: Vec
    heading: float
    """rad"""
    width: float
    length: float
    loc: FieldPath


@dataclass(frozen=True)
class _Piece:
    """A link's quadrilateral, or a stem's (part of ``owner``'s rigid piece)."""

    owner: str
    quad: Quad
    stem: bool
    loc: FieldPath

    @property
    def label(self) -> str:
        return f"a stem on link {self.owner!r}" if self.stem else f"link {self.owner!r}"


@dataclass(frozen=True)
class _Axis:
    joint: dict[str, Any]
    through: Vec
    direction: Vec
    width: float
    loc: FieldPath


@dataclass
class _Tree:
    links: dict[str, _Link]
    pieces: list[_Piece]
    axes: list[_Axis]


def _quad(start: Vec, heading: float, width: float, length: float, back: tuple[Vec, Vec] | None,
          front: tuple[Vec, Vec] | None) -> Quad:
    """(back right, front right, front left, back left) corners of a link between its ``back``
    and ``front`` lines (through, direction), each square to the link where None, mm."""
    d = _unit(heading)
    left = (-d[1], d[0])
    corners = []
    for sign in (-1.0, 1.0):
        on_side = _along(start, left, sign * width / 2.0)
        b = _meet(on_side, d, *back) if back else on_side
        f = _meet(on_side, d, *front) if front else _along(on_side, d, length)
        corners.append((b, f))
    (br, fr), (bl, fl) = corners
    return (br, fr, fl, bl)


def _axis_check(name: str, axis: float, incoming: float, outgoing: float, loc: FieldPath) -> None:
    for which, heading in (("incoming", incoming), ("outgoing", outgoing)):
        between = math.degrees(math.asin(min(1.0, abs(math.sin(axis - heading)))))
        if between < MIN_AXIS_TO_LINK_DEG:
            raise LocatedProblems([(
                f"joint {name!r}: axis is {between:.1f} deg from the {which} link; "
                f"it must be at least {MIN_AXIS_TO_LINK_DEG:.0f} deg from both links", loc + ("axis_deg",))])


def _sub_chain(tree: _Tree, first: _Link, links: list[dict[str, Any]], back: tuple[Vec, Vec] | None,
               stem: bool, owner: str, locs: list[FieldPath]) -> None:
    """Add ``first`` (the base, or a stem of ``owner`` starting on ``back``) and ``links`` behind it."""
    chain, axes = [first], []
    for link, loc in zip(links, locs, strict=True):
        prev = chain[-1]
        turn = link.get("heading_deg", 0.0)
        heading = prev.heading + math.radians(turn)
        joint = link["joint"]
        axis_deg = joint.get("axis_deg")
        axis = prev.heading + math.radians(axis_deg if axis_deg is not None else 90.0 + turn / 2.0)
        _axis_check(joint["name"], axis, prev.heading, heading, loc + ("joint",))
        start = _along(prev.start, _unit(prev.heading), prev.length)
        width = link.get("width_mm") or prev.width
        axes.append(_Axis(joint, start, _unit(axis), max(prev.width, width), loc + ("joint",)))
        chain.append(_Link(link["name"], start, heading, width, link["length_mm"], loc))
    tree.axes += axes
    for i, item in enumerate(chain):
        item_back = back if i == 0 else (axes[i - 1].through, axes[i - 1].direction)
        item_front = (axes[i].through, axes[i].direction) if i < len(axes) else None
        quad = _quad(item.start, item.heading, item.width, item.length, item_back, item_front)
        is_stem = stem and i == 0
        tree.pieces.append(_Piece(owner if is_stem else item.name, quad, is_stem, item.loc))
        if not is_stem:
            if item.name in tree.links:
                raise LocatedProblems([(f"duplicate link name {item.name!r}", item.loc + ("name",))])
            tree.links[item.name] = item


def _copies(branch: dict[str, Any]) -> list[tuple[dict[str, Any], str, float, bool]]:
    """(branch, name suffix, at_mm, mirrored) of every copy a branch entry makes."""
    out = []
    for k in range(branch.get("repeat", 1)):
        suffix = f"_{k + 1}" if k else ""
        at = branch["at_mm"] + k * branch.get("pitch_mm", 0.0)
        out.append((branch, suffix, at, False))
        if branch.get("mirror"):
            out.append((branch, suffix + branch.get("mirror_suffix", "_m"), at, True))
    return out


def _mirrored_link(link: dict[str, Any], suffix: str, mirrored: bool) -> dict[str, Any]:
    """A link of a copy: names suffixed; mirrored, its turns and axes reflected."""
    joint = {**link["joint"], "name": link["joint"]["name"] + suffix}
    out = {**link, "name": link["name"] + suffix, "joint": joint}
    if mirrored:
        out["heading_deg"] = -link.get("heading_deg", 0.0)
        if joint.get("axis_deg") is not None:
            joint["axis_deg"] = 180.0 - joint["axis_deg"]
    return out


def _side_range(tree: _Tree, parent: str, sign: float) -> tuple[float, float]:
    """Where the parent's side (left: sign +1) runs along its centre line, clear of the gaps at
    its ends, mm from its proximal end."""
    link = tree.links[parent]
    piece = next(p for p in tree.pieces if p.owner == parent and not p.stem)
    back, front = (piece.quad[3], piece.quad[2]) if sign > 0 else (piece.quad[0], piece.quad[1])
    d = _unit(link.heading)

    def t(p: Vec) -> float:
        return (p[0] - link.start[0]) * d[0] + (p[1] - link.start[1]) * d[1]

    gaps = {a.through: float(a.joint["gap_mm"]) / 2.0 for a in tree.axes}
    end = _along(link.start, d, link.length)
    return t(back) + gaps.get(link.start, 0.0), t(front) - gaps.get(end, 0.0)


def _branch(tree: _Tree, index: int, branch: dict[str, Any], suffix: str, at: float, mirrored: bool) -> None:
    loc = CHAIN + ("branches", index)
    parent = branch["parent"]
    if parent not in tree.links:
        raise LocatedProblems([(f"branch parent {parent!r} is not a link of the chain or of an earlier branch; "
                                f"known: {', '.join(tree.links)}", loc + ("parent",))])
    host = tree.links[parent]
    side = branch["side"] if not mirrored else {"left": "right", "right": "left"}[branch["side"]]
    sign = 1.0 if side == "left" else -1.0
    heading_deg = branch.get("heading_deg", 0.0) * (-1.0 if mirrored else 1.0)
    d = _unit(host.heading)
    normal = (-d[1] * sign, d[0] * sign)
    centre = _along(host.start, d, at)
    leave = _along(centre, normal, host.width / 2.0)
    heading = host.heading + sign * math.pi / 2.0 + math.radians(heading_deg)
    stem = _Link(f"{parent} stem", leave, heading, branch["width_mm"], branch["stem_mm"], loc)
    # the stem's side lines run back to the parent's centre line: where they cross its side is
    # the branch's footprint, which must lie on that side between the gaps at its ends
    lo, hi = _side_range(tree, parent, sign)
    db = _unit(heading)
    lb = (-db[1], db[0])
    foot = []
    for s in (-1.0, 1.0):
        corner = _meet(_along(leave, lb, s * branch["width_mm"] / 2.0), db, _along(host.start, normal, host.width / 2.0), d)
        foot.append((corner[0] - host.start[0]) * d[0] + (corner[1] - host.start[1]) * d[1])
    if min(foot) < lo - 1e-9 or max(foot) > hi + 1e-9:
        raise LocatedProblems([(
            f"branch leaving {parent!r} at {at:g} mm takes {min(foot):.2f} to {max(foot):.2f} mm along its {side} side, "
            f"which is free from {lo:.2f} to {hi:.2f} mm (between the gaps at its ends); move at_mm or narrow width_mm",
            loc + ("at_mm",))])
    links = [_mirrored_link(link, suffix, mirrored) for link in branch["links"]]
    _sub_chain(tree, stem, links, (host.start, d), True, parent, [loc + ("links", i) for i in range(len(links))])
    _check_first_axis(tree, parent, branch, heading_deg, loc)


def _check_first_axis(tree: _Tree, parent: str, branch: dict[str, Any], heading_deg: float, loc: FieldPath) -> None:
    """The first joint's chord (its axis across the stem) clear of the parent by half its gap and
    :data:`PARENT_CLEARANCE_MM`; else the least ``stem_mm`` that is."""
    axis, stem = tree.axes[-len(branch["links"])], tree.pieces[-len(branch["links"]) - 1]
    chord = shapely.LineString(stem.quad[1:3])  # its front edge: front right to front left
    host = next(p for p in tree.pieces if p.owner == parent and not p.stem)
    need = float(axis.joint["gap_mm"]) / 2.0 + PARENT_CLEARANCE_MM
    have = Polygon(host.quad).distance(chord)
    if have < need - 1e-9:
        more = math.ceil((need - have) / math.cos(math.radians(heading_deg)) * 100.0) / 100.0
        raise LocatedProblems([(
            f"joint {axis.joint['name']!r} is {have:.2f} mm from link {parent!r}: its gap would cut into {parent!r} "
            f"(half its gap and {PARENT_CLEARANCE_MM:g} mm clear: {need:.2f} mm); make stem_mm {branch['stem_mm'] + more:g}",
            loc + ("stem_mm",))])


def _check_overlaps(tree: _Tree) -> None:
    links = {p.owner: Polygon(p.quad) for p in tree.pieces if not p.stem}
    # a stem reaches into its parent (where it may cross its parent's other stems): only what is
    # outside counts; neighbours meet on their axis, with no area
    polygons = [Polygon(p.quad).difference(links[p.owner]) if p.stem else links[p.owner] for p in tree.pieces]
    index = shapely.STRtree(polygons)
    for i, piece in enumerate(tree.pieces):
        for j in sorted(int(k) for k in index.query(polygons[i])):
            other = tree.pieces[j]
            if j <= i:
                continue
            area = polygons[i].intersection(polygons[j]).area
            if area > AREA_TOLERANCE_MM2:
                raise LocatedProblems([(
                    f"{piece.label} and {other.label} overlap by {area:.2f} mm^2; change at_mm, headings, "
                    "widths or lengths so the branches stay apart", other.loc)])


def outline_of_branches(chain: dict[str, Any]) -> tuple[dict[str, Any], dict[FieldPath, FieldPath]]:
    """The outline form of a validated chain with branches (``Chain.model_dump`` data), and the
    map from the design's field paths of the outline to the chain's. Raises
    :class:`LocatedProblems` at the chain's fields, from the linkage (as its validator does)."""
    try:
        return _outline(chain)
    except LocatedProblems as err:
        raise LocatedProblems([(message, loc[1:]) for message, loc in err.problems]) from None


def _outline(chain: dict[str, Any]) -> tuple[dict[str, Any], dict[FieldPath, FieldPath]]:
    base = chain["base"]
    tree = _Tree({}, [], [])
    first = _Link(base["name"], (0.0, 0.0), 0.0, base["width_mm"], base["length_mm"], CHAIN + ("base",))
    links = list(chain.get("links", ()))
    _sub_chain(tree, first, links, None, False, base["name"], [CHAIN + ("links", i) for i in range(len(links))])
    for index, branch in enumerate(chain["branches"]):
        for copy, suffix, at, mirrored in _copies(branch):
            _branch(tree, index, copy, suffix, at, mirrored)
    _check_overlaps(tree)
    united = shapely.simplify(shapely.union_all([Polygon(p.quad) for p in tree.pieces], grid_size=GRID_MM), 0.0)
    if not isinstance(united, Polygon) or list(united.interiors):
        raise LocatedProblems([("the chain and its branches do not join into one outline without holes", CHAIN + ("branches",))])
    sources: dict[FieldPath, FieldPath] = {
        OUTLINE: CHAIN, OUTLINE + ("points_mm",): CHAIN + ("branches",), OUTLINE + ("links",): CHAIN,
        OUTLINE + ("base",): CHAIN + ("base", "name"),
    }
    named: list[dict[str, Any]] = []
    for piece in tree.pieces:
        if piece.stem:
            continue
        c = Polygon(piece.quad).centroid
        sources[OUTLINE + ("links", len(named))] = piece.loc
        named.append({"name": piece.owner, "at_mm": [c.x, c.y]})
    joints = []
    for k, axis in enumerate(tree.axes):
        half = axis.width / 2.0
        a, b = _along(axis.through, axis.direction, -half), _along(axis.through, axis.direction, half)
        spec = {key: value for key, value in axis.joint.items() if key != "axis_deg"}
        joints.append({**spec, "axis": {"from_mm": list(a), "to_mm": list(b)}})
        sources[OUTLINE + ("joints", k)] = axis.loc
        sources[OUTLINE + ("joints", k, "axis")] = axis.loc + ("axis_deg",)
    points = [[float(x), float(y)] for x, y in list(united.exterior.coords)[:-1]]
    return {"points_mm": points, "links": named, "base": base["name"], "joints": joints}, sources
