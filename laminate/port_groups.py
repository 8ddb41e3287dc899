"""Which edges of the port link the ports stand on, for which joints (see :mod:`laminate.ports`
for how a row of ports is laid out on one edge, :mod:`laminate.port_edges` for the edges).

The port link's joints (its *roots*), taken clockwise round its wall, are served by one row of
ports or by several: the cyclic order is cut into runs of neighbouring roots, and each run's
ports stand on an edge walked back from its first root, so every channel runs clockwise from its
port to its root along the wall without passing another run's root. One row for all the roots
is tried first (on any edge of the link, behind any root), then two rows, and so on up to one
per root. Behind one root the first edge walking back that holds the row takes it (its mouths
at the far end, away from the joints); among the roots and the cuts that fit with the fewest
rows, the one with the shortest channels wins: each channel's run from its port to the wall,
and along the wall to its root.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import TypeAlias

from shapely.geometry import LineString, Point
from shapely.geometry.base import BaseGeometry

from laminate.joint_regions import JointRegions, build_regions
from laminate.port_edges import edges_behind
from laminate.ports import Fan, Refusal, fans_behind

KeepOut: TypeAlias = Callable[[JointRegions, tuple[str, ...]], BaseGeometry]
"""what the ports behind the given roots must stay clear of"""


@dataclass(frozen=True)
class Run:
    """Neighbouring roots, clockwise, whose ports stand together behind the first of them."""

    roots: tuple[str, ...]
    channels: tuple[str, ...]
    """every channel through these roots, wall side first"""


def runs_of(roots: tuple[str, ...], lanes: dict[str, tuple[str, ...]]) -> Iterator[tuple[Run, ...]]:
    """Every cut of the cyclic order ``roots`` into runs: fewest runs first, then from the
    first root on."""
    n = len(roots)
    for k in range(1, n + 1):
        for first in range(n if k < n else 1):
            turned = roots[first:] + roots[:first]
            for cuts in itertools.combinations(range(1, n), k - 1):
                bounds = (0, *cuts, n)
                yield tuple(_run(turned[a:b], lanes) for a, b in itertools.pairwise(bounds))


def _run(roots: tuple[str, ...], lanes: dict[str, tuple[str, ...]]) -> Run:
    return Run(roots, tuple(c for r in roots for c in lanes[r] + (r,)))


def side_at_distance(regions: JointRegions, roots: tuple[str, ...], ring_mm: float) -> float | None:
    """How far ``ports.side_at_mm`` is from the nearest edge of the port link, mm (None unset)."""
    at = regions.design.ports.side_at_mm
    if at is None:
        return None
    edges = [e for r in roots for e in edges_behind(regions, r, ring_mm)]
    return min((e.line().distance(Point(at)) for e in edges), default=None)


def channel_cost_mm(regions: JointRegions, fan: Fan, run: Run, ring: LineString, lanes: dict[str, tuple[str, ...]]) -> float:
    """The length of the run's channels from their ports to the wall and along the wall to their
    roots (both faces), mm: what the shortest channels keep least."""
    own = sum(abs(fan.port_u[f][c] - fan.turn_u[c]) + abs(fan.port_v[f][c] - fan.lane_v[c])
              for f in fan.port_u for c in fan.channels)
    at = ring.project(Point(fan.start))
    wall = 0.0
    for root in run.roots:
        frame = regions.frame(root)
        to_root = (ring.project(Point(frame.to_plane(frame.chord_s[0], 0.0))) - at) % ring.length
        wall += len(fan.port_u) * (len(lanes[root]) + 1) * to_root
    return own + wall


@dataclass
class FanSearch:
    """The rows of ports tried for one port link (each run's options kept, as placing them is
    the costly part)."""

    regions: JointRegions
    ring: LineString
    keep_out: BaseGeometry
    lanes: dict[str, tuple[str, ...]]
    side_at: float | None
    tried: dict[tuple[Run, float], list[Fan] | Refusal] = dataclasses.field(default_factory=dict)

    def options(self, run: Run, extra_mm: float) -> list[Fan] | Refusal:
        key = (run, extra_mm)
        if key not in self.tried:
            self.tried[key] = fans_behind(self.regions, run.roots[0], run.channels, self.keep_out, self.ring.length,
                                          extra_mm, self.side_at)
        return self.tried[key]

    def best(self, run: Run, extra_mm: float) -> tuple[Fan, float] | Refusal:
        """The run's row, the first that fits walking back from its first root (mouths at the
        far end of the first edge that holds them, away from the joints), and the length of its
        channels, mm."""
        found = self.options(run, extra_mm)
        if isinstance(found, Refusal):
            return found
        return found[0].rekeyed(run.channels), channel_cost_mm(self.regions, found[0], run, self.ring, self.lanes)

    def ranked(self, roots: tuple[str, ...]) -> tuple[list[tuple[Run, ...]], list[Refusal]]:
        """The cuts into runs that fit, fewest runs and then shortest channels first; and the
        refusals met (the first: all roots in one run behind the first root)."""
        fitting: list[tuple[int, float, int, tuple[Run, ...]]] = []
        refusals: list[Refusal] = []
        for index, runs in enumerate(runs_of(roots, self.lanes)):
            if fitting and len(runs) > fitting[0][0]:
                break
            placed = [self.best(run, 0.0) for run in runs]
            bad = [p for p in placed if isinstance(p, Refusal)]
            if bad:
                refusals += bad
                continue
            fitting.append((len(runs), sum(p[1] for p in placed if not isinstance(p, Refusal)), index, runs))
        fitting.sort(key=lambda f: (f[0], round(f[1], 6), f[2]))
        return [f[3] for f in fitting], refusals


def other_fixes(regions: JointRegions, roots: tuple[str, ...], keep_out_of: KeepOut) -> list[str]:
    """What else would hold the ports, as a message names it: barb pads on this link, or any
    style on another link (``ports.link``)."""
    design = regions.design
    fixes = []
    if design.ports.style == "edge":
        barb = design.model_copy(update={"ports": design.ports.model_copy(update={"style": "barb"})})
        if _holds(dataclasses.replace(regions, design=barb), roots, keep_out_of):
            fixes.append("use `ports: {style: barb}` (pads fit on this link)")
    for link in regions.linkage.links:
        if link.name == regions.port_link:
            continue
        other = build_regions(design, regions.linkage, link.name)
        own = tuple(name for name, region in other.regions.items() if region.frame.near == link.name)
        if own and _holds(other, own, keep_out_of):
            fixes.append(f"put the ports on link {link.name!r} (`ports: {{link: {link.name}}}`)")
            break
    return fixes


def _holds(regions: JointRegions, roots: tuple[str, ...], keep_out_of: KeepOut) -> bool:
    """Whether the ports of every channel fit in one row behind one of ``roots``."""
    ring_mm = regions.linkage.outline.exterior.length
    everyone = tuple(regions.regions)
    keep_out = keep_out_of(regions, roots)
    return any(not isinstance(fans_behind(regions, r, everyone, keep_out, ring_mm), Refusal) for r in roots)
