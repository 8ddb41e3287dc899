"""Double pouch seals: a second weld line round each pouch whose ``seal_lines`` is 2.

The second line runs ``seal_line_spacing_mm`` outside the first (the pouch's seal path, half a
weld outside its interior), within its seal margin, and stops where it meets the pouch's own
channel (or port), on the channel's welds: the band between the two lines is a closed pocket, so
a leak through the first weld stays in it.
"""

from __future__ import annotations

import shapely
from shapely.geometry import LineString

from laminate.layout.lanes.joint_layout import JointLayout
from laminate.layout.routes.channels import Channel


def second_seal_lines(layouts: dict[str, JointLayout], channels: tuple[Channel, ...]) -> list[tuple[str, LineString]]:
    """(joint, line) for each piece of every second seal line, in joint order, mm."""
    out = []
    for channel in channels:
        layout = layouts[channel.joint]
        pouch = layout.joint.spec.pouch
        if pouch.seal_lines < 2:
            continue
        ring = layout.pouch_bonds[channel.face].buffer(pouch.seal_line_spacing_mm, join_style="mitre").exterior
        pieces = shapely.line_merge(ring.difference(shapely.union_all([channel.polygon, channel.port])))
        lines = [g for g in getattr(pieces, "geoms", [pieces]) if isinstance(g, LineString) and g.length > 0]
        out += [(channel.joint, line) for line in sorted(lines, key=lambda g: (-round(g.length, 6), round(g.coords[0][0], 6)))]
    return out
