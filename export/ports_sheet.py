"""The fabrication sheet's ports: where each tube goes, listed by position along the edge the
ports stand on, and the steps that make and plumb them (barb holes before pressing, tubes after
the release)."""

from __future__ import annotations

import math

import shapely

from export.files import barb_hole_file_name
from laminate.design.welds import bond_weld_mm
from laminate.layout.layers.paths import Laminate, barb_hole_layers
from laminate.layout.routes.channels import Channel


def _edge_words(channel: Channel) -> str:
    assert channel.port_edge is not None
    (x0, y0), (x1, y1) = channel.port_edge.coords[0], channel.port_edge.coords[-1]
    return f"({x0:.1f}, {y0:.1f}) to ({x1:.1f}, {y1:.1f}) mm"


def ports_section(laminate: Laminate) -> list[str]:
    """The ports, in order along their edge: label, joint, face, position, centre."""
    design = laminate.design
    ports = design.ports
    # ports on several edges (a link with no one edge for all): edge by edge, in the table's order
    edges = list(dict.fromkeys(_edge_words(c) for c in laminate.channels))
    channels = sorted(laminate.channels, key=lambda c: (edges.index(_edge_words(c)), round(c.port_along_mm, 6), c.face))
    where = " and from ".join(edges)
    if ports.style == "edge":
        weld = bond_weld_mm(design)
        width = min(_crossing(laminate, c) for c in laminate.channels) - weld
        intro = [
            f"Every channel ends in a mouth on the edge of link `{design.port_link}` from {where}, opened by "
            "hand after the release (see *Steps*: the release's film cut stops short of them). "
            f"A mouth is {width:.2f} mm wide inside its welds: a {ports.tube_od_mm:g} mm tube laid flat "
            f"takes {math.pi * ports.tube_od_mm / 2.0:.2f} mm. Top (`t`) and bottom (`b`) mouths alternate along the edge, "
            f"at least {ports.tube_od_mm + ports.face_clearance_mm:g} mm apart centre to centre. Each is marked beside it "
            "with its number and face on its own face (the bottom's read from below).",
        ]
        header = "| # | along the edge (mm) | label | joint | face | mouth centre on the edge (mm) |"
    else:
        intro = [
            f"Every channel ends in a round pad on link `{design.port_link}`, in rows along its edge from {where}; "
            f"a {ports.barb_od_mm:g} mm hole in the pad's outer ply takes a flanged barb ({ports.barb_flange_mm:g} mm flange "
            "between the plies). The bottom face's row stands behind the top's. Each pad is marked beside it with its number "
            "and face on its own face (the bottom's read from below).",
        ]
        header = "| # | along the edge (mm) | label | joint | face | pad centre (mm) |"
    lines = ["## Ports", "", *intro, "", header, "|---|---|---|---|---|---|"]
    for order, c in enumerate(channels, start=1):
        x, y = c.port_centre
        lines.append(f"| {order} | {c.port_along_mm:.2f} | {c.label_text()} | {c.joint} | {c.face} | ({x:.2f}, {y:.2f}) |")
    return lines


def _crossing(laminate: Laminate, channel: Channel) -> float:
    """The drawn width of the channel's mouth where it crosses the outline, mm."""
    region = shapely.union_all([laminate.layouts[channel.joint].pouch_interior, channel.polygon, channel.port])
    return float(laminate.linkage.outline.exterior.intersection(region).length)


def barb_step(laminate: Laminate) -> str:
    """Before the pouch sheets are pressed: the barb holes, each in its outer ply ('' for edge ports)."""
    files = [f"`cut/{barb_hole_file_name(i, layer)}` for {layer}" for i, layer, _ in barb_hole_layers(laminate)]
    if not files:
        return ""
    ports = laminate.design.ports
    return (
        f" First the barb holes ({ports.barb_od_mm:g} mm): cut them in one ply alone, on paper, with {' and '.join(files)} "
        "(its sheet outline too, so the ply comes out the sheet's size). Seat a flanged barb in each hole from the inside, "
        f"its {ports.barb_flange_mm:g} mm flange flat on the ply and its stem out through the hole; that ply goes on the "
        "outside when the two are pressed (the upper ply for a top layer, the lower for a bottom one), edges together, "
        "with a silicone pad over the stems (assumption), and the pressed pair is laid in the scored outline as the "
        "barb-hole file was."
    )
