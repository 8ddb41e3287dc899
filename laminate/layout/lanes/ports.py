"""Ports on the port link: where the channels fan out to the tubes, for each pouch and face.

Every channel starts at the port link (the base, or ``ports.link``) and runs along the outline's
wall to the joints beyond (see :mod:`laminate.layout.lanes.lanes`). The ports of a row stand together on one
straight edge of the port link's wall, walking back round the outline from a joint: the channels
run along the edge at their lane offsets, the innermost turns off first and every channel one
pitch further back than the one inside it (a staircase), each turns inward to its own port line,
and runs along it (``u`` along the edge away from the joint, ``v`` inward):

- ``edge`` ports: on to the next edge of the link, past the outline, widening into a mouth a
  tube goes into once it is cut open (after the release, by blade, on the part edge). Top and bottom mouths alternate along
  that edge, half a port pitch apart, so two tubes never share a spot; each mouth's label
  stands between its line and the next, inward of the mouths.
- ``barb`` ports: to a round pad in a row across the edge, for a barb through a hole in the
  pad's outer ply; the bottom face's row stands behind the top's, so no two barbs share a spot;
  each pad's label stands behind it.

Which edges are tried is :mod:`laminate.layout.lanes.port_edges`; which edges take which ports (one row, the
two faces on two edges, or rows over several edges) is :mod:`laminate.layout.lanes.port_groups`. Ports that
fit nowhere are a DesignError naming the link, the joint, the edge behind it and the length
along it and width across it that are missing there, every edge tried with its length, and the
other settings that would hold them.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass
from typing import TypeAlias

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from laminate.design.spec import Design
from laminate.layout.base.frames import Vec, full_height_intervals
from laminate.layout.base.port_sizes import FACES, LABEL_GAP_MM, LABEL_HEIGHT_MM, PortSizes, port_sizes
from laminate.layout.lanes.port_edges import Edge, edges_behind
from laminate.layout.regions.joint_regions import JointRegions

# A mouth edge may meet the edge its channels run along at this angle from square at most,
# degrees, so the mouths cross it without one wall of a mouth far longer than the other.
MOUTH_EDGE_SKEW_DEG = 45.0
# Slack when testing that the fan lies inside the link's edge bond, mm.
FIT_TOL_MM = 1e-6

_PortLines: TypeAlias = dict[str, dict[str, float]]
"""face -> channel -> mm"""


@dataclass(frozen=True)
class Fan:
    """The row of ports on one straight edge of the port link (edge frame ``u``, ``v``)."""

    root: str
    link: str
    origin: Vec
    """the edge's end nearer the root"""
    u: Vec
    """along the edge, away from the root"""
    v: Vec
    """across it, into the link"""
    channels: tuple[str, ...]
    """the joints fed, wall side first"""
    turn_u: dict[str, float]
    lane_v: dict[str, float]
    """each channel's offset from the wall along the edge, mm"""
    port_v: dict[str, dict[str, float]]
    """face -> channel -> the line across the row its port stands on, mm"""
    port_u: dict[str, dict[str, float]]
    """face -> channel -> barb: its pad's centre; edge: where its line meets the mouth edge, mm"""
    footprint: Polygon
    sizes: PortSizes
    mouth_edge: LineString | None = None
    """edge style: the straight edge the mouths cross"""
    mode: str = "pads"
    """pads (barb style); corner: mouths on the next edge, at the end of each port line; side:
    mouths on this edge, each port line stepping down to it at ``port_u``"""
    faces: tuple[str, ...] = FACES
    """the faces whose ports it holds (both, or one when the faces stand on two edges)"""

    def point(self, u: float, v: float) -> Vec:
        return (
            self.origin[0] + u * self.u[0] + v * self.v[0],
            self.origin[1] + u * self.u[1] + v * self.v[1],
        )

    @property
    def start(self) -> Vec:
        """A wall point just beyond the outermost turn, where the bundle's wall walk begins."""
        return self.point(self.turn_u[self.channels[0]] + 1.0, 0.0)

    def rekeyed(self, channels: tuple[str, ...]) -> Fan:
        """The same fan with its per-channel values given to ``channels`` by position."""
        by = lambda values: dict(zip(channels, (values[c] for c in self.channels), strict=True))  # noqa: E731
        return dataclasses.replace(
            self, channels=channels, turn_u=by(self.turn_u), lane_v=by(self.lane_v),
            port_v={f: by(v) for f, v in self.port_v.items()}, port_u={f: by(u) for f, u in self.port_u.items()},
        )


def _rect(near: np.ndarray, u: np.ndarray, v: np.ndarray, u0: float, u1: float, v0: float, v1: float) -> Polygon:
    return Polygon([tuple(near + u * a + v * c) for a, c in ((u0, v0), (u1, v0), (u1, v1), (u0, v1))])


@dataclass(frozen=True)
class EdgeFrame:
    """An edge's (u, v) frame with the interface of a RouteFrame (``s`` = v across, ``t`` = u)."""

    near: np.ndarray
    u: np.ndarray
    v: np.ndarray

    def to_plane(self, s: float, t: float) -> Vec:
        p = self.near + self.v * s + self.u * t
        return (float(p[0]), float(p[1]))

    def rect(self, s0: float, s1: float, t0: float, t1: float) -> Polygon:
        return Polygon([self.to_plane(s0, t0), self.to_plane(s1, t0), self.to_plane(s1, t1), self.to_plane(s0, t1)])

    def locals(self, coords: np.ndarray) -> np.ndarray:
        d = np.asarray(coords, dtype=float) - self.near
        return np.stack([d @ self.v, d @ self.u], axis=1)


_FanFrame: TypeAlias = tuple[Edge, np.ndarray, np.ndarray, float, float]
"""a candidate fan's edge, its u and v, the lowest u its staircase reaches and how far in its rows reach, mm"""
_Placed: TypeAlias = tuple[_PortLines | None, Polygon | None, float, float, LineString | None]
"""port_u (None when the edge does not take them), footprint, length needed and given along the edge, mouth line"""


@dataclass(frozen=True)
class _Try:
    """What one edge offered when the ports did not fit on it."""

    edge: Edge
    need_u: float
    need_v: float
    have_u: float
    have_v: float


@dataclass(frozen=True)
class Refusal:
    """What the edges behind one joint offered when its bundle's ports fitted on none."""

    root: str
    channels: tuple[str, ...]
    edges: tuple[Edge, ...]
    """every edge tried"""
    nearest: _Try | None
    """the first try that says what it missed"""


def fans_behind(
    regions: JointRegions, root: str, channels: tuple[str, ...], keep_out: BaseGeometry, stop_mm: float,
    extra_mm: float = 0.0, side_at: float | None = None, face: str | None = None,
) -> list[Fan] | Refusal:
    """Every way the ports of ``channels`` (wall side first) fit on an edge behind joint
    ``root``, in the order tried (edge style: mouths on the next edge, then on the edge itself);
    with ``side_at`` (the distance from ``ports.side_at_mm`` to the nearest edge of the link),
    only those whose mouths stand on an edge that near it. ``keep_out`` is what they must stay
    clear of (the joint regions); the walk back along the wall goes at most ``stop_mm``;
    ``extra_mm`` moves the staircase that much further from the joint. With ``face``, rows of
    that face's ports alone (no other face's ports between them). A Refusal when none fits."""
    design = regions.design
    link = regions.port_link
    inner = regions.linkage.link(link).polygon.buffer(-design.channels.min_bond_mm + FIT_TOL_MM, join_style="mitre")
    sizes = port_sizes(design, len(regions.linkage.joints))
    if face is not None:
        sizes = dataclasses.replace(sizes, face_shift_u=0.0, face_shift_v=0.0)
    edges = edges_behind(regions, root, stop_mm)
    first: _Try | None = None
    fans = []
    for edge, mouths, mode in _candidates(design, sizes, edges, side_at):
        fan = _try_edge(design, sizes, channels, link, (edge, mouths, mode), keep_out, inner, extra_mm)
        if isinstance(fan, Fan):
            fans.append(dataclasses.replace(fan, root=root) if face is None else _one_face(fan, root, face))
        elif first is None and math.isfinite(fan.need_u):
            first = fan
    return fans or Refusal(root, channels, tuple(edges), first)


def _one_face(fan: Fan, root: str, face: str) -> Fan:
    """The row laid out for both faces at once with no shift between them, holding ``face``'s."""
    return dataclasses.replace(fan, root=root, port_v={face: fan.port_v["top"]}, port_u={face: fan.port_u["top"]}, faces=(face,))


def _candidates(design: Design, sizes: PortSizes, edges: list[Edge],
                side_at: float | None) -> list[tuple[Edge, Edge | None, str]]:
    """(fan edge, mouth edge, mode) to try, in order: barb pads on each edge; edge mouths on
    the edge after each (corner), then on each edge itself (side), those on a free edge (outer
    corners at both ends) first; with ``side_at``, only those whose mouths are on an edge that
    near ``ports.side_at_mm``."""
    if sizes.style == "barb":
        return [(e, None, "pads") for e in edges]
    out: list[tuple[Edge, Edge | None, str]] = [(e, m, "corner") for e, m in itertools.pairwise(edges)]
    out += [(e, e, "side") for e in edges]
    if design.ports.side_at_mm is not None and side_at is not None:
        target = Point(design.ports.side_at_mm)
        out = [c for c in out if c[1] is not None and c[1].line().distance(target) <= side_at + FIT_TOL_MM]
    # mouths on a free edge first: one between two outer corners, away from the joints' arms
    free = [id(e) for i, e in enumerate(edges) if 0 < i < len(edges) - 1 and e.convex > 0 and edges[i + 1].convex > 0]
    return sorted(out, key=lambda c: id(c[1]) not in free)


def _port_lines(design: Design, sizes: PortSizes, channels: tuple[str, ...], mode: str,
                lane_v: dict[str, float]) -> tuple[_PortLines, float]:
    """face -> channel -> the line across the row each port stands on; and how far in the rows
    reach (their labels included), mm."""
    ch = design.channels
    w, b = ch.width_mm, ch.min_bond_mm
    if mode == "side":
        # the lanes step in deep enough that each mouth and its label fit below them
        drop = design.ports.mouth_depth_mm + sizes.flare + LABEL_GAP_MM + sizes.label
        lines = {c: lane_v[c] + drop for c in channels}
        return {face: dict(lines) for face in FACES}, max(lines.values()) + w / 2.0 + b
    first_v = b + (sizes.mouth_drawn / 2.0 if mode == "corner" else sizes.pad_radius)
    port_v = {
        face: {c: first_v + k * sizes.pitch + (sizes.face_shift_v if face == "bottom" else 0.0) for k, c in enumerate(channels)}
        for face in FACES
    }
    last = max(port_v["bottom"].values())
    return port_v, last + max(sizes.pitch / 2.0 + LABEL_HEIGHT_MM / 2.0, sizes.pad_radius, sizes.mouth_drawn / 2.0)


def _try_edge(design: Design, sizes: PortSizes, channels: tuple[str, ...], link: str, candidate: tuple[Edge, Edge | None, str],
              keep_out: BaseGeometry, inner: BaseGeometry, extra_mm: float) -> Fan | _Try:
    """A Fan on this edge, or a _Try saying what it needs and what it offered."""
    edge, mouths, mode = candidate
    ch = design.channels
    w, b = ch.width_mm, ch.min_bond_mm
    pitch = w + b
    u, v = edge.u, np.array((-edge.u[1], edge.u[0]))
    m = len(channels)
    lane_v = {c: b + w / 2.0 + k * pitch for k, c in enumerate(channels)}
    port_v, reach_v = _port_lines(design, sizes, channels, mode, lane_v)
    if mode == "corner":
        after = sizes.label + LABEL_GAP_MM + sizes.flare + design.ports.mouth_depth_mm
    elif mode == "side":
        after = m * sizes.pitch + sizes.mouth_drawn + b
    else:
        after = 2 * sizes.pad_radius + sizes.face_shift_u + LABEL_GAP_MM + sizes.label
    stair = m * pitch + w / 2.0 + b
    start = _u_start(design, edge, reach_v, keep_out, extra_mm, stair + after)
    turn_u = {c: start + b + w / 2.0 + (m - 1 - k) * pitch for k, c in enumerate(channels)}
    runs_from = turn_u[channels[0]] + w / 2.0 + b
    low_u = min(turn_u.values()) - w / 2.0
    frame = (edge, u, v, low_u, reach_v)
    placed: _Placed
    if mode == "corner":
        assert mouths is not None  # a corner candidate has its mouth edge
        placed = _edge_ports(design, sizes, mouths, frame, port_v, runs_from)
    elif mode == "side":
        placed = _side_ports(design, sizes, frame, channels, runs_from)
    else:
        placed = _barb_ports(sizes, frame, port_v, runs_from)
    port_u, footprint, need_u, have_u, mouth_line = placed
    fits = port_u is not None and need_u <= have_u + FIT_TOL_MM and turn_u[channels[0]] + 1.0 <= edge.length + FIT_TOL_MM
    if fits and port_u is not None and footprint is not None:  # fits only with ports, which have a footprint
        fan = Fan(
            channels[0], link, (float(edge.near[0]), float(edge.near[1])), (float(u[0]), float(u[1])), (float(v[0]), float(v[1])),
            channels, turn_u, lane_v, port_v, port_u, footprint, sizes, mouth_line, mode,
        )
        if _fits_link(design, fan, inner) and not footprint.intersects(keep_out):
            return fan
    span = min(need_u, have_u) - b - 1e-3
    across = full_height_intervals(EdgeFrame(edge.near, u, v), inner, b, 1e4, max(low_u, 0.0), max(span, low_u + 1e-3))
    top = across[0][1] if across and across[0][0] <= b + 1e-6 else b
    return _Try(edge, need_u, reach_v, have_u, min(top, 1e4))


def _u_start(design: Design, edge: Edge, v_top: float, keep_out: BaseGeometry, extra_mm: float, span_u: float) -> float:
    """Where the staircase can begin along the edge: clear of the wall's corner at its near end
    and of everything in ``keep_out`` it would overlap, nearest first."""
    ch = design.channels
    u, v = edge.u, np.array((-edge.u[1], edge.u[0]))
    deepest = ch.min_bond_mm + ch.width_mm + (len(design.joints) - 1) * (ch.width_mm + ch.min_bond_mm)
    start = deepest * math.tan(min(edge.convex, math.radians(170.0)) / 2.0)
    band = _rect(edge.near, u, v, -1.0, edge.length + 1.0, 0.0, v_top + ch.min_bond_mm)
    blocking = keep_out.intersection(band)
    parts = sorted(
        (float(((pts - edge.near) @ u).min()), float(((pts - edge.near) @ u).max()))
        for g in getattr(blocking, "geoms", [blocking])
        if isinstance(g, Polygon) and g.area > 1e-9
        for pts in [shapely.get_coordinates(g)]
    )
    for lo, hi in parts:  # push the fan past every obstacle it would overlap, nearest first
        if lo < start + span_u + 1.0:
            start = max(start, hi)
    return start + extra_mm


def _fits_link(design: Design, fan: Fan, inner: BaseGeometry) -> bool:
    """The staircase, runs and labels inside the link's edge bond (the mouths cross its edge)."""
    b = design.channels.min_bond_mm
    body = fan.footprint.intersection(_rect(np.asarray(fan.origin), np.asarray(fan.u), np.asarray(fan.v), -1e4, 1e4, b, 1e4))
    if fan.mouth_edge is not None:
        body = body.difference(fan.mouth_edge.buffer(design.ports.mouth_depth_mm + fan.sizes.flare + fan.sizes.mouth_drawn))
    return inner.covers(body)


def _edge_ports(design: Design, sizes: PortSizes, mouths: Edge, frame: _FanFrame, port_v: _PortLines,
                runs_from: float) -> _Placed:
    """Edge style: where each port line meets the mouth edge. (port_u, footprint, the length
    along the edge the staircase, labels and mouths need, what the edge gives, mouth line);
    port_u None when the mouth edge does not take them."""
    edge, u, v, low_u, reach_v = frame
    mu = mouths.u
    sin = abs(float(u[0] * mu[1] - u[1] * mu[0]))
    line = LineString([mouths.near, mouths.far])
    if sin < math.cos(math.radians(MOUTH_EDGE_SKEW_DEG)) or mouths.convex <= 0.0:
        return None, None, math.inf, 0.0, line  # skewed, or round an inside corner (away from the link)
    half = sizes.mouth_drawn / 2.0
    slant = half * abs(float(u @ mu)) / sin  # a skewed edge meets a mouth's two walls apart
    # where each port line meets the mouth edge's line: on the edge itself, a mouth and a bond
    # short of its far end, or the mouths do not fit across (the width missing is then measured)
    span = float(np.linalg.norm(mouths.far - mouths.near))
    on_edge = True
    port_u: dict[str, dict[str, float]] = {}
    for face, lines in port_v.items():
        port_u[face] = {}
        for c, pv in lines.items():
            p = edge.near + v * pv
            k = _cross(mu, mouths.near - p) / _cross(mu, u)  # p + u k lies on the mouth edge's line
            along = float((p + u * k - mouths.near) @ mu)
            on_edge = on_edge and half <= along <= span - half - design.channels.min_bond_mm
            port_u[face][c] = float((p + u * k - edge.near) @ u)
    nearest = min(min(d.values()) for d in port_u.values())
    need = runs_from + sizes.label + LABEL_GAP_MM + sizes.flare + design.ports.mouth_depth_mm + slant
    end_u = max(max(d.values()) for d in port_u.values()) + slant
    return port_u if on_edge else None, _rect(edge.near, u, v, low_u, end_u, 0.0, reach_v), need, nearest, line


def _side_ports(design: Design, sizes: PortSizes, frame: _FanFrame, channels: tuple[str, ...], runs_from: float) -> _Placed:
    """Side mouths, on the fan's own edge: past the staircase, each port line steps down to the
    edge in turn, the wall side first, top and bottom faces half a pitch apart."""
    edge, u, v, low_u, reach_v = frame
    first = runs_from + sizes.mouth_drawn / 2.0
    port_u = {
        face: {c: first + k * sizes.pitch + (sizes.face_shift_v if face == "bottom" else 0.0) for k, c in enumerate(channels)}
        for face in FACES
    }
    last = max(port_u["bottom"].values())
    end_u = last + sizes.pitch / 2.0 + LABEL_HEIGHT_MM / 2.0
    need = end_u + sizes.mouth_drawn / 2.0 + design.channels.min_bond_mm
    line = LineString([edge.near, edge.far])
    return port_u, _rect(edge.near, u, v, low_u, end_u, 0.0, reach_v), need, edge.length, line


def _cross(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _barb_ports(sizes: PortSizes, frame: _FanFrame, port_v: _PortLines, runs_from: float) -> _Placed:
    """Barb style: a row of pads across the edge per face, the bottom's behind the top's."""
    edge, u, v, low_u, reach_v = frame
    row = runs_from + sizes.pad_radius
    port_u = {face: dict.fromkeys(port_v[face], row + (sizes.face_shift_u if face == "bottom" else 0.0)) for face in FACES}
    end_u = row + sizes.face_shift_u + sizes.pad_radius + LABEL_GAP_MM + sizes.label
    return port_u, _rect(edge.near, u, v, low_u, end_u, 0.0, reach_v), end_u, edge.length, None
