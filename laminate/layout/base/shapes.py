"""The polygons and boundary rings of any shapely geometry, in an order that does not depend on
how GEOS happened to return them (so the files written from them are byte-identical)."""

from __future__ import annotations

import shapely
from shapely.geometry import LinearRing, Polygon
from shapely.geometry.base import BaseGeometry


def polygons(geometry: BaseGeometry) -> list[Polygon]:
    """The polygons of a (multi)polygon or collection, largest first then by position."""
    if geometry.is_empty:
        return []
    if isinstance(geometry, Polygon):
        return [geometry]
    out = [g for part in getattr(geometry, "geoms", []) for g in polygons(part)]
    return sorted(out, key=lambda p: (-round(p.area, 6), round(p.bounds[0], 6), round(p.bounds[1], 6)))


def rings(geometry: BaseGeometry) -> list[LinearRing]:
    """Every boundary ring of a (multi)polygon, normalised: exteriors CCW, holes CW."""
    out = []
    for piece in polygons(geometry):
        polygon = shapely.geometry.polygon.orient(piece, 1.0)
        out.append(LinearRing(polygon.exterior.coords))
        out.extend(LinearRing(interior.coords) for interior in polygon.interiors)
    return out
