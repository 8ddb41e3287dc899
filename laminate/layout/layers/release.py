"""The release cut: what frees the bonded stack from its frame, and nothing more.

Two processes on their own pens (see :data:`laminate.design.stack.ReleaseProcess`):

- ``film_cut``: the part outline, through the films (and the adhesive edge) that still span the
  moat; it uses the pouch films' kerf, so the films come out at the nominal outline. It seals
  the plies it cuts (it is a cut-and-bond), so it stops short of every edge mouth: each mouth
  keeps a gap in it as wide as the mouth's outer weld edges plus ``fixtures.release.
  mouth_clearance_mm`` and half the film cut's melt each side, where the films (a tab of both
  pouch sheets) stay whole until they are cut by hand, with a blade, which opens the mouth.
- ``bridge_cut``: only across each FR4 bridge, ``fixtures.release.bridge_overlap_mm`` past each
  side of it, along the outline grown by half the rigid layer's kerf (where the rigid layer's own
  cuts put the FR4 edge); everywhere else the FR4 was cut already by the moat.

Pure functions of the validated design and its nominal geometry. Each path is returned as
``(process, shape, kind)``; :mod:`laminate.layout.layers.paths` makes them laser paths.
"""

from __future__ import annotations

import itertools
from typing import cast

import shapely
from shapely.geometry import LinearRing, LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.ops import substring

from laminate.design.release_settings import BRIDGE_CUT, FILM_CUT, release_kerfs_mm, release_weld_width_mm
from laminate.design.spec import Design
from laminate.design.stack import ReleaseProcess
from laminate.design.welds import bond_weld_mm
from laminate.layout.layers.kerf import grow_kept


def _rings(region: BaseGeometry) -> list[LinearRing]:
    out = []
    for piece in getattr(region, "geoms", [region]):
        polygon = shapely.geometry.polygon.orient(piece, 1.0)
        out.append(LinearRing(polygon.exterior.coords))
        out.extend(LinearRing(interior.coords) for interior in polygon.interiors)
    return out


def _intervals_across(ring: LineString, bridges: tuple[Polygon, ...], overlap: float) -> list[tuple[float, float]]:
    """Arc-length intervals of ``ring`` across each bridge it crosses, ``overlap`` longer at each
    end, merged where they meet (positions may run past the ring's length: it is closed)."""
    length = ring.length
    spans = []
    for bridge in bridges:
        crossing = ring.intersection(bridge)
        if crossing.length <= 0:
            continue
        at = sorted(ring.project(Point(c)) for c in shapely.get_coordinates(crossing))
        gaps = [b - a for a, b in itertools.pairwise(at)] + [at[0] + length - at[-1]]
        start = (gaps.index(max(gaps)) + 1) % len(at)  # the crossing lies opposite its widest gap
        s0, s1 = at[start], at[start - 1] if start else at[-1]
        if s1 < s0:
            s1 += length
        spans.append((s0 - overlap, s1 + overlap))
    merged: list[tuple[float, float]] = []
    for a, b in sorted(spans):
        if merged and a <= merged[-1][1]:
            merged[-1] = (merged[-1][0], max(merged[-1][1], b))
        else:
            merged.append((a, b))
    return merged


def bridge_cut_lines(design: Design, outline: Polygon, bridges: tuple[Polygon, ...]) -> list[LineString]:
    """The pieces of the bridge-kerf release line across each bridge, running
    ``bridge_overlap_mm`` along the line past each of its sides."""
    kerf = release_kerfs_mm(design)[BRIDGE_CUT]
    lines = []
    for ring in _rings(grow_kept(outline, kerf)):
        line = LineString(ring.coords)
        length = line.length
        doubled = LineString(list(line.coords) + list(line.coords)[1:])  # to run past the start
        for a, b in _intervals_across(line, bridges, design.fixtures.release.bridge_overlap_mm):
            if b - a >= length:
                lines.append(line)  # bridges all round: the whole ring
                continue
            shift = length if a < 0 else 0.0
            lines.append(cast(LineString, substring(doubled, a + shift, b + shift)))  # a < b: a LineString
    return sorted(lines, key=lambda g: (round(g.coords[0][0], 6), round(g.coords[0][1], 6)))


def mouth_gap_zone(design: Design, mouth: Polygon) -> Polygon:
    """Where the film cut may not run near an edge mouth (drawn between its weld centre lines):
    the mouth out to its welds' outer edges, then ``mouth_clearance_mm`` of clear film, then the
    half of the film cut's own melt that reaches past the end of its path, mm."""
    reach = bond_weld_mm(design) / 2.0 + design.fixtures.release.mouth_clearance_mm + release_weld_width_mm(design) / 2.0
    return mouth.buffer(reach, join_style="mitre")


def _normalised(spans: list[tuple[float, float]], length: float) -> list[tuple[float, float]]:
    """Arc-length ``spans`` on a closed line of ``length``, each starting in [0, length), sorted
    and merged, the last merged onto the first where it wraps round past it."""
    merged: list[tuple[float, float]] = []
    for a, b in sorted((a % length, a % length + b - a) for a, b in spans):
        if merged and a <= merged[-1][1]:
            merged[-1] = (merged[-1][0], max(merged[-1][1], b))
        else:
            merged.append((a, b))
    if len(merged) > 1 and merged[-1][1] >= merged[0][0] + length:
        merged[0] = (merged[-1][0] - length, max(merged[0][1], merged[-1][1] - length))
        merged.pop()
    return merged


def _pieces(line: LineString, spans: list[tuple[float, float]]) -> list[LineString]:
    """The pieces of the closed ``line`` along arc-length ``spans`` (-length <= start < end <= 2 length)."""
    length = line.length
    doubled = LineString(list(line.coords) + list(line.coords)[1:])
    return [cast(LineString, substring(doubled, a + (length if a < 0 else 0.0), b + (length if a < 0 else 0.0)))
            for a, b in spans if b > a]


def _mouth_spans(design: Design, line: LineString, mouths: tuple[Polygon, ...]) -> list[tuple[float, float]]:
    zones = tuple(mouth_gap_zone(design, mouth) for mouth in mouths)
    return _normalised(_intervals_across(line, zones, 0.0), line.length) if zones else []


def _film_lines(design: Design, outline: Polygon) -> list[LineString]:
    return [LineString(ring.coords) for ring in _rings(grow_kept(outline, release_kerfs_mm(design)[FILM_CUT]))]


def film_cut_lines(design: Design, outline: Polygon, mouths: tuple[Polygon, ...]) -> list[LinearRing | LineString]:
    """The film cut: the outline grown by half the films' kerf, less a gap at each edge mouth
    (see :func:`mouth_gap_zone`); a closed ring where no mouth crosses it."""
    lines: list[LinearRing | LineString] = []
    for line in _film_lines(design, outline):
        spans = _mouth_spans(design, line, mouths)
        if not spans:
            lines.append(LinearRing(line.coords))
            continue
        between = [(end, start) for (_, end), (start, _) in zip(spans, [*spans[1:], (spans[0][0] + line.length, 0.0)],
                                                                  strict=True)]
        lines += _pieces(line, between)
    return sorted(lines, key=lambda g: (round(g.coords[0][0], 6), round(g.coords[0][1], 6)))


def film_cut_gaps(design: Design, outline: Polygon, mouths: tuple[Polygon, ...]) -> list[LineString]:
    """The stretches of the film cut's line it leaves uncut, one across each edge mouth (or
    run of mouths closer together than their gaps): the film tabs cut by hand, mm."""
    gaps = [piece for line in _film_lines(design, outline) for piece in _pieces(line, _mouth_spans(design, line, mouths))]
    return sorted(gaps, key=lambda g: (round(g.coords[0][0], 6), round(g.coords[0][1], 6)))


def release_paths(design: Design, outline: Polygon, bridges: tuple[Polygon, ...],
                  mouths: tuple[Polygon, ...] = ()) -> list[tuple[ReleaseProcess, LinearRing | LineString, str]]:
    """The film cut round the outline, stopping short of each edge mouth in ``mouths``, then the
    bridge cuts, as ``(process, shape, kind)``."""
    paths: list[tuple[ReleaseProcess, LinearRing | LineString, str]] = [
        (FILM_CUT, line, "release" if line.is_ring else "release_open") for line in film_cut_lines(design, outline, mouths)
    ]
    paths += [(BRIDGE_CUT, line, "bridge") for line in bridge_cut_lines(design, outline, bridges)]
    return paths
