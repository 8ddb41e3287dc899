"""True shortfalls: when a joint is too narrow, by how much to widen which link so it fits.

The message of a joint whose pouch group does not fit beside its lanes gives the millimetres
missing along the axis. For a chain it also gives what to change in the file: the width of the
link (or both links) at the joint. That amount is found on the design itself: the chain is
rebuilt with the link widened and the joint measured again exactly as the build measures it,
and the least widening that fits (by bisection, rounded up to the 0.01 mm the message prints) is
reported; so adding it to the named ``width_mm`` makes the joint fit.
"""

from __future__ import annotations

from typing import Any

from shapely.geometry import Point
from shapely.geometry.base import BaseGeometry

from laminate.design.errors import DesignError, round_up
from laminate.design.spec import Design, design_from_data
from laminate.design.yamlio import FieldPath
from laminate.layout.base.joint_sizes import group_mm, group_parts
from laminate.layout.base.walls import cw_ring, ring_walk
from laminate.layout.lanes.joint_layout import free_span, lanes_band
from laminate.layout.linkage.links import build_linkage
from laminate.layout.regions.joint_regions import JointRegions, build_regions

BISECTION_STEPS = 16
# Most widening tried, as a multiple of the shortfall along the axis (an axis 20 degrees from
# its link needs about 1/sin(20) = 2.9 times more width than axis length), plus a margin, mm.
MOST_WIDENING_FACTOR = 4.0
MOST_WIDENING_MARGIN_MM = 20.0


def lane_band(regions: JointRegions, name: str, n_lanes: int) -> BaseGeometry | None:
    """The band the lanes of a chain joint take: as the build makes it, from the outline's wall
    (a chain's only corridor follows the outline)."""
    if not n_lanes:
        return None
    design = regions.design
    region = regions.regions[name]
    frame = region.frame
    ring = cw_ring(regions.linkage.outline)
    reach = 4.0 * (region.half_length_mm + n_lanes * (design.channels.width_mm + design.channels.min_bond_mm) + 10.0)
    left = frame.to_plane(frame.chord_s[0], 0.0)
    at = ring.project(Point(left))
    behind = ring.interpolate((at - reach) % ring.length)
    walk = ring_walk(ring, (behind.x, behind.y), left, reach)
    return lanes_band(design, region, walk, n_lanes)


def _chain_width_fields(design: Design) -> dict[str, tuple[FieldPath, float]]:
    """link -> (field path of its width, its width in effect), for a chain."""
    chain = design.linkage.chain
    assert chain is not None
    out: dict[str, tuple[FieldPath, float]] = {chain.base.name: (("linkage", "chain", "base", "width_mm"), chain.base.width_mm)}
    width = chain.base.width_mm
    for index, link in enumerate(chain.links):
        width = link.width_mm or width
        out[link.name] = (("linkage", "chain", "links", index, "width_mm"), width)
    return out


def _widened(design: Design, widths: dict[str, float]) -> Design | None:
    data: dict[str, Any] = design.model_dump(mode="json", exclude_none=True)
    chain = data["linkage"]["chain"]
    for name, width in widths.items():
        if chain["base"]["name"] == name:
            chain["base"]["width_mm"] = width
        for link in chain["links"]:
            if link["name"] == name:
                link["width_mm"] = width
    try:
        return design_from_data(data)
    except DesignError:
        return None


def _fits(design: Design, name: str, n_lanes: int) -> bool:
    try:
        regions = build_regions(design, build_linkage(design), only=(name,))
    except DesignError:
        return False
    span = free_span(regions.regions[name], lane_band(regions, name, n_lanes))
    return span[1] - span[0] + 1e-9 >= group_mm(design, regions.regions[name].frame.joint.spec)


def chain_widening(design: Design, name: str, near: str, far: str, n_lanes: int, missing: float) -> dict[str, float] | None:
    """The least widening of ``near``, ``far`` or both (each by the same amount) that makes the
    chain joint ``name`` fit, mm per link; None when none does."""
    fields = _chain_width_fields(design)
    most = MOST_WIDENING_FACTOR * missing + MOST_WIDENING_MARGIN_MM
    best: dict[str, float] | None = None
    for names in ((near,), (far,), (near, far)):
        def trial(delta: float, names: tuple[str, ...] = names) -> bool:
            variant = _widened(design, {n: fields[n][1] + delta for n in names})
            return variant is not None and _fits(variant, name, n_lanes)

        if not trial(most):
            continue
        lo, hi = 0.0, most
        for _ in range(BISECTION_STEPS):
            mid = (lo + hi) / 2.0
            lo, hi = (lo, mid) if trial(mid) else (mid, hi)
        delta = round_up(hi)
        if not trial(delta):
            delta = round_up(hi + 0.01)
        if best is None or delta * len(names) < sum(best.values()) - 1e-9:
            best = dict.fromkeys(names, delta)
    return best


def too_narrow(regions: JointRegions, name: str, span: tuple[float, float], lanes: tuple[str, ...]) -> DesignError:
    """The error of a joint whose pouch group does not fit beside its lanes."""
    design = regions.design
    region = regions.regions[name]
    frame = region.frame
    spec = frame.joint.spec
    channels = design.channels
    group = group_mm(design, spec)
    have = max(span[1] - span[0], 0.0)
    missing = round_up(group - have)
    lane_text = (
        f"the {len(lanes)} channel(s) passing to {', '.join(lanes)} "
        f"({channels.width_mm:g} mm wide, {channels.min_bond_mm:g} mm bonds) and the edge bonds"
        if lanes else "the edge bonds"
    )
    lo, hi = region.s_range
    at = frame.to_plane((lo + hi) / 2.0, 0.0)
    message = (
        f"joint {name!r} is too narrow: its pouch group needs {group:.2f} mm along the axis "
        f"({group_parts(design, spec)}) but links {frame.near!r} and {frame.far!r} give "
        f"{max(hi - lo, 0):.2f} mm within {region.half_length_mm:.2f} mm of the axis at ({at[0]:.1f}, {at[1]:.1f}) mm, "
        f"of which {lane_text} leave {have:.2f} mm; {missing:.2f} mm missing along the axis"
    )
    if design.linkage.chain is not None:
        widen = chain_widening(design, name, frame.near, frame.far, len(lanes), missing)
        if widen:
            fields = _chain_width_fields(design)
            changes = " and ".join(f"link {n!r} {d:.2f} mm wider (width_mm {fields[n][1] + d:g})" for n, d in widen.items())
            message += f": make {changes}"
    return design.error(message, design.joint_field(name))
