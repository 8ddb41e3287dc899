"""The bending gaps: each joint's axis line clipped to the outline (its chord), and the strip of
the joint's gap width round it, cut wherever it lies inside the outline next to the chord and
carried on past the outline so the cut runs out cleanly on both sides, however the outline steps
or slants there, never into another part of the outline."""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon

from laminate.design.spec import Design
from laminate.layout.linkage.plane import SNAP_MM, AxisInput

# An outline vertex this close beyond where a gap's side crosses the outline becomes that corner
# of the gap, mm: left, a micro-edge at the link's corner no laser cuts, which GEOS's buffers read
# as a neck ~200 times its size (they drop vertices within 1 % of the distance).
GAP_CORNER_SNAP_MM = 0.01


def chord_of(design: Design, outline: Polygon, axis: AxisInput) -> LineString:
    """The stretch of the axis line inside the outline that holds the axis point, or the
    nearest one. An edge of the outline lying on the axis (the step between links of different
    widths) is part of it whichever side of the line round-off puts the edge: edges whose ends
    are both within :data:`SNAP_MM` of the line count, and stretches that close are one."""
    minx, miny, maxx, maxy = outline.bounds
    reach = 2.0 * math.hypot(maxx - minx, maxy - miny) + 1.0
    (px, py), (dx, dy) = axis.through, axis.direction
    line = LineString([(px - dx * reach, py - dy * reach), (px + dx * reach, py + dy * reach)])
    cut = line.intersection(outline)
    spans = []
    for g in getattr(cut, "geoms", [cut]):
        if isinstance(g, LineString) and g.length > 0:
            s = (shapely.get_coordinates(g) - (px, py)) @ np.array((dx, dy))
            spans.append((float(s.min()), float(s.max())))
    ring = shapely.get_coordinates(outline.exterior)
    rel = ring - (px, py)
    along = rel @ np.array((dx, dy))
    off = np.abs(rel @ np.array((-dy, dx)))
    on = off <= SNAP_MM
    for k in np.nonzero(on[:-1] & on[1:])[0]:
        spans.append((float(min(along[k], along[k + 1])), float(max(along[k], along[k + 1]))))
    if not spans:
        loc = axis.loc + ("axis",) if design.linkage.outline else axis.loc
        raise design.error(f"joint {axis.spec.name!r}: its axis line does not cross the outline", loc)
    merged: list[list[float]] = []
    for lo, hi in sorted(spans):
        if merged and lo <= merged[-1][1] + SNAP_MM:
            merged[-1][1] = max(merged[-1][1], hi)
        else:
            merged.append([lo, hi])
    lo, hi = min(merged, key=lambda sp: 0.0 if sp[0] <= 0.0 <= sp[1] else min(abs(sp[0]), abs(sp[1])))
    return LineString([(px + dx * lo, py + dy * lo), (px + dx * hi, py + dy * hi)])


def gap_of(outline: Polygon, chord: LineString, gap_mm: float) -> Polygon:
    """The strip of ``gap_mm`` round the chord: where it is inside the outline next to the chord,
    and where it is outside the outline beyond it, out to the moat."""
    (x0, y0), (x1, y1) = chord.coords[0], chord.coords[-1]
    length = chord.length
    d = np.array(((x1 - x0) / length, (y1 - y0) / length))
    start = np.array((x0, y0))
    minx, miny, maxx, maxy = outline.bounds
    reach = 2.0 * math.hypot(maxx - minx, maxy - miny) + 1.0
    strip = LineString([start - d * reach, start + d * (length + reach)]).buffer(gap_mm / 2.0, cap_style="flat")
    inside = strip.intersection(outline)
    middle = Point(chord.interpolate(0.5, normalized=True))
    parts = [g for g in getattr(inside, "geoms", [inside]) if isinstance(g, Polygon) and not g.is_empty]
    core = _corners_onto_vertices(min(parts, key=lambda g: g.distance(middle)), outline, start, d, gap_mm)
    s = (shapely.get_coordinates(core) - start) @ d
    over = gap_mm + 1.0  # past the outline far enough that the cut runs out into the moat
    ends = LineString([start + d * (s.min() - over), start + d * (s.max() + over)]).buffer(gap_mm / 2.0, cap_style="flat")
    outside = ends.difference(outline)
    # from another overlay, a piece beyond the outline meets the core only to round-off (or a
    # snapped corner away): onto its corners, or the union leaves it off and the gap stops short
    touching = [shapely.snap(g, core, GAP_CORNER_SNAP_MM) for g in getattr(outside, "geoms", [outside])
                if isinstance(g, Polygon) and g.distance(core) < SNAP_MM]
    gap = shapely.union_all([core, *touching])
    return gap if isinstance(gap, Polygon) else max(getattr(gap, "geoms", [gap]), key=lambda g: g.area)


def _corners_onto_vertices(core: Polygon, outline: Polygon, start: np.ndarray, d: np.ndarray, gap_mm: float) -> Polygon:
    """The gap inside the outline, each corner moved onto an outline vertex within
    :data:`GAP_CORNER_SNAP_MM` beyond its side: the link's corner is that vertex."""
    ring = shapely.get_coordinates(outline.exterior)[:-1]
    beyond = ring[np.abs((ring - start) @ np.array((-d[1], d[0]))) > gap_mm / 2.0 + SNAP_MM]
    if not len(beyond):
        return core
    coords = shapely.get_coordinates(core.exterior)
    dist = np.linalg.norm(coords[:, None, :] - beyond[None, :, :], axis=2)
    nearest = dist.argmin(axis=1)
    near = dist[np.arange(len(coords)), nearest] < GAP_CORNER_SNAP_MM
    if not near.any():
        return core
    coords[near] = beyond[nearest[near]]
    return Polygon(coords[:-1])


def check_gaps_apart(design: Design, chords: list[LineString], axes: list[AxisInput]) -> None:
    tree = shapely.STRtree(chords)
    widest = max(a.spec.gap_mm for a in axes)
    left, right = tree.query(chords, predicate="dwithin", distance=widest)
    for i, j in sorted(zip(left.tolist(), right.tolist(), strict=True)):
        if j <= i:
            continue
        clearance = chords[i].distance(chords[j])
        need = (axes[i].spec.gap_mm + axes[j].spec.gap_mm) / 2.0
        if clearance <= need:
            raise design.error(
                f"joints {axes[i].spec.name!r} and {axes[j].spec.name!r}: their gaps "
                f"{'cross' if clearance == 0 else 'touch'}, so the link between them would fall apart",
                axes[j].loc,
            )
