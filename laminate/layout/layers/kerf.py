"""Kerf compensation: where to put a cut path so the laser leaves parts at nominal size.

A CO2 laser burns away a strip one kerf wide centred on the path it follows. Drawn on the
nominal edge, a cut leaves kept material half a kerf short on every cut edge. So each cut path
moves half the kerf into what is thrown away: a removed region (slot, gap, window, cut-out)
shrinks by half the kerf, an outline of kept material (the sheet, the released part) grows by
half the kerf, and a hole circle shrinks its radius by half the kerf. Bond and mark paths cut
nothing away and are never offset. A kerf of 0 returns its input unchanged (the same object),
so an uncompensated build is reproduced exactly.

Pure functions of shapely geometry; mitre joins keep the corners of rectangles and polygons
sharp, as the nominal geometry has them.
"""

from __future__ import annotations

from shapely.geometry.base import BaseGeometry

# Corners sharper than this mitre ratio are bevelled by the offset; 10 keeps every corner down
# to about 11 degrees sharp, far sharper than any feature this tool draws.
MITRE_LIMIT = 10.0


def shrink_removed(region: BaseGeometry, kerf_mm: float) -> BaseGeometry:
    """The path region for a removed ``region``: eroded by half the kerf, mm."""
    if kerf_mm == 0 or region.is_empty:
        return region
    return region.buffer(-kerf_mm / 2.0, join_style="mitre", mitre_limit=MITRE_LIMIT)


def grow_kept(outline: BaseGeometry, kerf_mm: float) -> BaseGeometry:
    """The path region for the outline of kept material: dilated by half the kerf, mm."""
    if kerf_mm == 0 or outline.is_empty:
        return outline
    return outline.buffer(kerf_mm / 2.0, join_style="mitre", mitre_limit=MITRE_LIMIT)


def hole_radius(radius_mm: float, kerf_mm: float) -> float:
    """The path radius of a hole of nominal ``radius_mm``, mm."""
    return radius_mm - kerf_mm / 2.0 if kerf_mm else radius_mm
