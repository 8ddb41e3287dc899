"""Walls and offsets: the outline's boundary walked clockwise, and curves and bands beside it.

Shared by the lane plan, the ports and the routes: a channel is an offset curve of the wall its
corridor follows, and the room a bundle takes is the band of its width beside that wall. Every
offset uses mitre joins, so the corners of a polygonal wall stay corners and curves at
different offsets of one wall are at least their difference apart.
"""

from __future__ import annotations

from typing import cast

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.ops import substring

# Offset curves: mitre joins, bevelled only where a corner is sharper than this mitre ratio.
MITRE_LIMIT = 10.0
# Collinear vertices of a wall within this distance of the line are dropped, mm.
SIMPLIFY_MM = 1e-9
# Segments of a wall shorter than this are dropped, mm.
SLIVER_MM = 1e-6


def cw_ring(polygon: Polygon) -> LineString:
    """The exterior walked clockwise (the part on the right), as a line."""
    return LineString(shapely.geometry.polygon.orient(polygon, -1.0).exterior.coords)


def ring_walk(ring: LineString, start: tuple[float, float], end: tuple[float, float], past: float) -> LineString:
    """The clockwise ``ring`` from ``start`` to ``past`` mm beyond ``end`` (at most once round)."""
    coords = list(ring.coords)
    doubled = LineString(coords + coords[1:] + coords[1:])
    length = ring.length
    a = ring.project(Point(start))
    b = ring.project(Point(end))
    if b < a:
        b += length
    # a < b + past: shapely's substring is a LineString (a Point only for an empty stretch)
    walk = shapely.simplify(cast(LineString, substring(doubled, a, min(b + past, a + length))), SIMPLIFY_MM)
    return without_slivers(walk)


def without_slivers(line: LineString) -> LineString:
    """``line`` without segments shorter than :data:`SLIVER_MM` (a start projected next to a
    vertex leaves one, whose direction is round-off and whose offset goes astray)."""
    coords = shapely.get_coordinates(line)
    keep = [0]
    for k in range(1, len(coords)):
        if np.linalg.norm(coords[k] - coords[keep[-1]]) > SLIVER_MM:
            keep.append(k)
    if len(keep) < 2:
        return line
    if keep[-1] != len(coords) - 1:
        keep[-1] = len(coords) - 1  # end where the line ends
    return LineString(coords[keep])


def offsets_of(walk: LineString, distances: list[float]) -> tuple[LineString, ...]:
    """The curves at each of ``distances`` to the right of ``walk`` (into the part), each in one
    piece (where an offset breaks, its longest piece)."""
    curves = shapely.offset_curve(np.full(len(distances), walk, dtype=object), -np.asarray(distances, dtype=float),
                                  join_style="mitre", mitre_limit=MITRE_LIMIT)
    pieces = (c if isinstance(c, LineString) else _one_piece(c) for c in curves)
    return tuple(_exact_mitres(walk, c, d) for c, d in zip(pieces, distances, strict=True))


# GEOS simplifies a line by this share of the distance before it offsets or buffers it (its
# buffer simplify factor): it drops each vertex where the line turns toward the offset side
# (a corner of the part, for the right side) lying closer than that to its neighbours' chord.
GEOS_SIMPLIFY = 0.01


def without_shallow_corners(walk: LineString, reach_mm: float) -> LineString:
    """``walk`` without the corners at the ends of its steps GEOS drops when it offsets or bands
    it by up to ``reach_mm`` (see :data:`GEOS_SIMPLIFY`; a corner beside a segment shorter than
    that share of the reach, and as close to its neighbours' chord), each cut off into the part:
    then offsets and bands at every distance follow one wall past each step. Left to GEOS, a
    step shorter than 1 % of a distance is gone from the farther offsets and kept, with its
    mitre, in the nearer, which then reach toward the farther (a 0.04 mm step left two channels
    1.92 mm apart at a 2.2 mm pitch), and a channel's buffer cuts the step its centre line took
    off the wall toward the edge. Shallow corners between long edges stay: the ports' rows
    stand along those edges."""
    tol = GEOS_SIMPLIFY * reach_mm
    coords = [tuple(c) for c in shapely.get_coordinates(walk)]
    changed = True
    while changed and len(coords) > 2:
        changed = False
        for k in range(1, len(coords) - 1):
            (x0, y0), (x1, y1), (x2, y2) = coords[k - 1], coords[k], coords[k + 1]
            turns_right = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0) < 0.0
            step = min(float(np.hypot(x1 - x0, y1 - y0)), float(np.hypot(x2 - x1, y2 - y1))) < tol
            if turns_right and step and LineString([coords[k - 1], coords[k + 1]]).distance(Point(coords[k])) < tol:
                del coords[k]
                changed = True
                break
    return walk if len(coords) == len(walk.coords) else LineString(coords)


# GEOS joins two offset segments at one of their ends, not at their mitre, where those ends lie
# closer than this share of the distance (its OFFSET_SEGMENT_SEPARATION_FACTOR): at a turn of
# the wall under about 1e-3 rad, on the outside of the turn.
_GEOS_SEPARATION = 1e-3
# An offset vertex is GEOS's end point of an offset segment within this, mm (it computes it as
# the wall vertex plus the distance along the normal, good to round-off).
_END_TOL_MM = 1e-9


def _exact_mitres(walk: LineString, curve: LineString, distance: float) -> LineString:
    """``curve`` with each vertex GEOS put at an offset segment's end (see :data:`_GEOS_SEPARATION`)
    moved to its mitre, the point ``distance`` from both wall segments. At the end point it is
    ``distance * (1 - cos(turn))`` nearer the other segment (2.4e-8 mm at 1.655 mm and a 0.01 deg
    turn), so a channel laid a bond from the wall there came a hair inside its bond."""
    wall = shapely.get_coordinates(walk)
    if len(wall) < 3:
        return curve
    step = np.diff(wall, axis=0)
    unit = step / np.linalg.norm(step, axis=1)[:, None]
    normal = np.stack([unit[:, 1], -unit[:, 0]], axis=1)  # to the right, into the part
    n0, n1 = normal[:-1], normal[1:]
    cos = np.einsum("ij,ij->i", n0, n1)
    small = (cos < 1.0) & (cos > np.cos(2.0 * _GEOS_SEPARATION))
    if not small.any():
        return curve
    coords = shapely.get_coordinates(curve).copy()
    for k in np.flatnonzero(small):
        vertex = wall[k + 1]
        mitre = vertex + distance * (n0[k] + n1[k]) / (1.0 + cos[k])
        for end in (vertex + distance * n0[k], vertex + distance * n1[k]):
            near = np.linalg.norm(coords - end, axis=1) <= _END_TOL_MM * max(1.0, distance)
            coords[near] = mitre
    return LineString(coords)


def _one_piece(curve: BaseGeometry) -> LineString:
    merged = shapely.line_merge(curve)
    if isinstance(merged, LineString):
        return merged
    return max((g for g in merged.geoms if isinstance(g, LineString)), key=lambda g: g.length)


def band(walk: LineString, width: float) -> Polygon:
    """The strip ``width`` wide to the right of ``walk``."""
    return walk.buffer(-width, single_sided=True, join_style="mitre", mitre_limit=MITRE_LIMIT)


def inward(ring: LineString, point: tuple[float, float]) -> tuple[float, float]:
    """Unit vector into the part at a point of the clockwise ``ring`` (to the right of it)."""
    at = ring.project(Point(point))
    a = ring.interpolate(max(at - 1e-3, 0.0))
    c = ring.interpolate(min(at + 1e-3, ring.length))
    dx, dy = c.x - a.x, c.y - a.y
    n = float(np.hypot(dx, dy))
    return (dy / n, -dx / n)


def first_crossing(curve: LineString, line: LineString, after: float = -1.0) -> float | None:
    """Distance along ``curve`` of its first crossing with ``line`` beyond ``after``, or None."""
    hit = curve.intersection(line)
    points = [g for g in getattr(hit, "geoms", [hit]) if isinstance(g, Point)]
    points += [Point(c) for g in getattr(hit, "geoms", [hit]) if isinstance(g, LineString) for c in g.coords[:1]]
    along = sorted(curve.project(p) for p in points)
    beyond = [x for x in along if x > after + 1e-9]
    return beyond[0] if beyond else None


def up_to(curve: LineString, line: LineString) -> LineString:
    """``curve`` up to where it first crosses ``line`` (all of it if never)."""
    at = first_crossing(curve, line)
    return curve if at is None else cast(LineString, substring(curve, 0.0, at))  # at > 0: a LineString
