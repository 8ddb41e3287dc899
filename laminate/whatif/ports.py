"""What else would hold ports that fit on no edge: the lane plan tried again on the same regions
with barb pads, and on regions rebuilt with the ports on each other link."""

from __future__ import annotations

import dataclasses

from laminate.design.errors import DesignError
from laminate.layout.lanes.lanes import plan_lanes
from laminate.layout.lanes.port_refusals import PortsRefused, no_room
from laminate.layout.regions.joint_regions import JointRegions, build_regions


def with_fixes(refused: PortsRefused) -> DesignError:
    """The refusal again, naming the other settings that would hold the ports."""
    return no_room(refused.regions, refused.refusals, other_fixes(refused.regions))


def other_fixes(regions: JointRegions) -> list[str]:
    """What else lays the ports out, as a message names it: barb pads on this link, or the ports
    on another link (``ports.link``)."""
    design = regions.design
    fixes = []
    if design.ports.style == "edge":
        barb = design.model_copy(update={"ports": design.ports.model_copy(update={"style": "barb"})})
        if _plans(dataclasses.replace(regions, design=barb)):
            fixes.append("use `ports: {style: barb}` (pads fit on this link)")
    for link in regions.linkage.links:
        if link.name != regions.port_link and _plans(build_regions(design, regions.linkage, link.name)):
            fixes.append(f"put the ports on link {link.name!r} (`ports: {{link: {link.name}}}`)")
            break
    return fixes


def _plans(regions: JointRegions) -> bool:
    """Whether the lane plan succeeds (the ports, corridors and pouches all fit)."""
    try:
        plan_lanes(regions)
    except DesignError:
        return False
    return True
