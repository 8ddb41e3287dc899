"""Ports that fit on no edge: the one-line refusal naming the link, the joint, the edge behind it
and the length along it and width across it missing there, every edge tried, and the other
settings that would hold the ports."""

from __future__ import annotations

import numpy as np

from laminate.design.errors import DesignError, round_up
from laminate.layout.lanes.port_edges import Edge
from laminate.layout.lanes.ports import Refusal
from laminate.layout.regions.joint_regions import JointRegions


class PortsRefused(DesignError):
    """Ports that fit on no edge of the port link, with what they were tried on: a what-if above
    the layout (:mod:`laminate.whatif.ports`) tries other settings on ``regions`` and names those
    that would hold them."""

    def __init__(self, regions: JointRegions, refusals: list[Refusal]) -> None:
        self.regions = regions
        self.refusals = refusals
        error = no_room(regions, refusals, [])
        super().__init__(error.problems, error.file)


def no_room(regions: JointRegions, refusals: list[Refusal], fixes: list[str]) -> DesignError:
    """The refusal of ports that fit on no edge: what the first edge tried behind the first
    joint misses (the length and width to add there), every edge tried with its length, and
    ``fixes``, the other settings that would hold them."""
    design = regions.design
    link = regions.port_link
    first = refusals[0]
    n = len(first.channels)
    edges = _tried_edges(refusals)
    if first.nearest is None:
        where = "no straight edge" if design.ports.style == "barb" else "no straight edge followed by another for the mouths"
        head = f"link {link!r} has {where} behind joint {first.root!r} for its {n} port(s)"
    else:
        head = _shortfall(regions, first)
    tried = "; ".join(f"{e.words()} behind joint {root!r}" for root, e in edges) or "none"
    if design.ports.side_at_mm is not None:
        tried += " (only the edge nearest ports.side_at_mm takes the mouths)"
    return design.error(f"{head}; edges tried, on one edge or spread over several: {tried}; {_fix_words(fixes)}", ("linkage",))


def _tried_edges(refusals: list[Refusal]) -> list[tuple[str, Edge]]:
    """Every edge of the refusals, each once (behind the joint it was first walked back from)."""
    seen: set[tuple[float, ...]] = set()
    out = []
    for refusal in refusals:
        for e in refusal.edges:
            key = tuple(round(float(c), 3) for c in (*e.near, *e.far))
            if key not in seen:
                seen.add(key)
                out.append((refusal.root, e))
    return out


def _fix_words(fixes: list[str]) -> str:
    if not fixes:
        return "lengthen that edge by the length missing, or widen the link"
    return "lengthen that edge by the length missing, or " + ", or ".join(fixes)


def _shortfall(regions: JointRegions, refusal: Refusal) -> str:
    """What the first edge that says so misses: the length along it and the width across it."""
    design = regions.design
    failure = refusal.nearest
    assert failure is not None  # only called with a try that measured its shortfall
    frame = regions.frame(refusal.root)
    edge = failure.edge
    short_v = max(0.0, failure.need_v - failure.have_v)
    short_u = max(0.0, failure.need_u - failure.have_u)
    if short_v > 0:
        # widening the link moves its wall out by half the extra width; the joint's end of the
        # edge slides along the axis with it, which can shorten the edge
        u = edge.u
        v = np.array((-u[1], u[0]))
        a = np.asarray(frame.axis)
        if abs(a @ v) > 1e-9:
            short_u += max(0.0, -(short_v / 2.0) / float(a @ v) * float(a @ u))
    near, far = edge.near, edge.far
    what = ("the staircase, the mouths and their labels" if design.ports.style == "edge"
            else "the staircase, the pads and their labels")
    return (
        f"link {regions.port_link!r} has no room for its {len(refusal.channels)} port(s) per face: on its edge from "
        f"({near[0]:.1f}, {near[1]:.1f}) to ({far[0]:.1f}, {far[1]:.1f}) mm behind joint {refusal.root!r}, {what} need "
        f"{failure.need_u:.2f} mm along the edge and {failure.need_v + design.channels.min_bond_mm:.2f} mm across it; "
        f"{round_up(short_u):.2f} mm of length and {round_up(short_v):.2f} mm of width missing"
    )
