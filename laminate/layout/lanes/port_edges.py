"""The straight edges of the port link the ports may stand on (see :mod:`laminate.layout.lanes.ports`).

Walking back (counter-clockwise) round the outline from a joint of the port link, the wall runs
along the link's own edges until it meets the link's previous joint, where it leaves the link
(into that joint's gap). Those edges, collinear pieces merged and the ends in a joint's gap
trimmed off, are where that joint's bundle of channels can have its ports: its channels then run
from the ports clockwise along the wall to the joint, meeting no other joint on the way. Walked
back from every joint of the port link in turn, the edges cover every straight edge of the link
that no joint touches.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Point
from shapely.geometry.base import BaseGeometry

from laminate.layout.base.walls import cw_ring
from laminate.layout.regions.joint_regions import JointRegions

# Edges within this angle are one straight edge, radians (the outline's vertices sit on a
# 1e-9 mm grid, so a straight edge split at a vertex turns by far less).
STRAIGHT_RAD = 1e-7


@dataclass(frozen=True)
class Edge:
    """One straight edge of the wall, from the end met first walking back to the other."""

    near: np.ndarray
    far: np.ndarray
    convex: float
    """the wall's convex turn at the near end, radians (0 for a concave one)"""

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.far - self.near))

    @property
    def u(self) -> np.ndarray:
        return (self.far - self.near) / self.length

    def line(self) -> LineString:
        return LineString([self.near, self.far])

    def words(self) -> str:
        """The edge as a message names it: its ends and its length, mm."""
        x0, y0, x1, y1 = (round(float(c), 1) + 0.0 for c in (*self.near, *self.far))  # + 0.0: no "-0.0"
        return f"({x0:.1f}, {y0:.1f}) to ({x1:.1f}, {y1:.1f}) mm ({self.length:.1f} mm)"


def edges_behind(regions: JointRegions, root: str, stop_mm: float) -> list[Edge]:
    """The straight edges of the port link walking back from joint ``root``'s wall end, for at
    most ``stop_mm``, up to where the walk leaves the link (their ends may lie in a joint's
    gap: those are trimmed off)."""
    linkage = regions.linkage
    frame = regions.frame(root)
    polygon = linkage.link(regions.port_link).polygon
    edges = _straight_edges_back(cw_ring(linkage.outline), frame.to_plane(frame.chord_s[0], 0.0), stop_mm)
    trim = max((j.spec.gap_mm for j in linkage.joints), default=0.0) + 1e-3
    return _on_link(edges, polygon.boundary.buffer(1e-6), trim)


def _straight_edges_back(ring: LineString, start: tuple[float, float], stop: float) -> list[Edge]:
    """The straight edges met walking back (counter-clockwise) along the clockwise ``ring`` from
    ``start``, for at most ``stop`` mm, collinear edges merged."""
    coords = shapely.get_coordinates(ring)[:-1]
    n = len(coords)
    at = ring.project(Point(start))
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(np.vstack([coords, coords[:1]]), axis=0), axis=1))])
    index = int(np.searchsorted(cum, at, side="right")) - 1  # edge index..index+1 holds start
    ahead = coords[(index + 1) % n]
    if np.linalg.norm(ahead - np.asarray(start)) < 1e-9:
        ahead = coords[(index + 2) % n]
    points = [ahead, np.asarray(start, dtype=float)]
    walked, k = 0.0, index
    while walked < stop and len(points) <= n + 2:
        vertex = coords[k % n]
        if np.linalg.norm(vertex - points[-1]) > 1e-9:
            walked += float(np.linalg.norm(vertex - points[-1]))
            points.append(vertex)
        k -= 1
    return _merged(points)


def _merged(points: list[np.ndarray]) -> list[Edge]:
    """Edges between ``points[1:]`` (``points[0]`` is the wall ahead of the start), collinear
    ones merged, each with the wall's turn at its near end."""
    edges: list[list] = []
    for a, b in itertools.pairwise(points[1:]):
        if edges:
            pa, pb = edges[-1]
            d0, d1 = (pb - pa) / np.linalg.norm(pb - pa), (b - a) / np.linalg.norm(b - a)
            if abs(d0[0] * d1[1] - d0[1] * d1[0]) < STRAIGHT_RAD and d0 @ d1 > 0:
                edges[-1][1] = b
                continue
        edges.append([a, b])
    out = []
    for i, (a, b) in enumerate(edges):
        after = points[0] if i == 0 else edges[i - 1][0]
        d_in, d_out = (a - b) / np.linalg.norm(a - b), (after - a) / np.linalg.norm(after - a)
        cross = d_in[0] * d_out[1] - d_in[1] * d_out[0]
        angle = float(np.arctan2(abs(cross), float(d_in @ d_out)))
        out.append(Edge(a, b, angle if cross < 0 else 0.0))  # a right turn of a clockwise wall is convex
    return out


def _on_link(edges: list[Edge], on_link: BaseGeometry, trim: float) -> list[Edge]:
    """The edges of the walk back that lie on the port link's own outline, from the first to
    where the walk leaves the link (an edge running on past it, along a neighbour beyond a
    joint's gap, is cut where it leaves)."""
    out: list[Edge] = []
    for e in edges:
        piece = _piece_on(e, on_link, trim) if e.length > 2 * trim else None
        if piece is None:
            if out:
                break
            continue
        out.append(piece)
        if piece.length < e.length - 1e-6:  # leaves the link here
            break
    return out


def _piece_on(e: Edge, on_link: BaseGeometry, trim: float) -> Edge | None:
    """The part of edge ``e`` on the link from its near end (less ``trim``), if any."""
    start = e.near + e.u * trim
    along = LineString([start, e.far]).intersection(on_link)
    pieces = [g for g in getattr(along, "geoms", [along]) if isinstance(g, LineString) and not g.is_empty]
    piece = next((g for g in pieces if g.distance(Point(start)) < 1e-6), None)
    if piece is None:
        return None
    reach = max(float((np.asarray(c) - e.near) @ e.u) for c in piece.coords)
    if reach >= e.length - 1e-6:
        return e
    return Edge(e.near, e.near + e.u * reach, e.convex) if reach > 3 * trim else None
