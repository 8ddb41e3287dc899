"""Which edges of the port link the ports stand on, for which joints (see :mod:`laminate.layout.lanes.ports`
for how a row of ports is laid out on one edge, :mod:`laminate.layout.lanes.port_edges` for the edges).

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
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TypeAlias

from shapely.geometry import LineString, Point
from shapely.geometry.base import BaseGeometry

from laminate.layout.lanes.port_edges import edges_behind
from laminate.layout.lanes.ports import Fan, Refusal, fans_behind
from laminate.layout.regions.joint_regions import JointRegions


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


Placed: TypeAlias = tuple[tuple[Fan, ...], float]
"""a run's rows (one for both faces, or one per face) and the length of their channels, mm"""


@dataclass
class FanSearch:
    """The rows of ports tried for one port link (each run's options kept, as placing them is
    the costly part)."""

    regions: JointRegions
    ring: LineString
    keep_out: BaseGeometry
    lanes: dict[str, tuple[str, ...]]
    side_at: float | None
    tried: dict[tuple[Run, float, str | None], list[Fan] | Refusal] = dataclasses.field(default_factory=dict)
    refusals: list[Refusal] = dataclasses.field(default_factory=list)

    def options(self, run: Run, extra_mm: float, face: str | None = None) -> list[Fan] | Refusal:
        key = (run, extra_mm, face)
        if key not in self.tried:
            self.tried[key] = fans_behind(self.regions, run.roots[0], run.channels, self.keep_out, self.ring.length,
                                          extra_mm, self.side_at, face)
        return self.tried[key]

    def place(self, run: Run, extra_mm: float, split: bool) -> Placed | Refusal:
        """The run's row, the first that fits walking back from its first root (mouths at the
        far end of the first edge that holds them, away from the joints); or, ``split``, the
        top face's first row and the bottom's first on another edge."""
        if not split:
            found = self.options(run, extra_mm)
            if isinstance(found, Refusal):
                return found
            fans: tuple[Fan, ...] = (found[0],)
        else:
            tops, bottoms = self.options(run, extra_mm, "top"), self.options(run, extra_mm, "bottom")
            if isinstance(tops, Refusal):
                return tops
            if isinstance(bottoms, Refusal):
                return bottoms
            other = [f for f in bottoms if _edge_key(f) != _edge_key(tops[0])]
            if not other:
                return Refusal(run.roots[0], run.channels, (), None)
            fans = (tops[0], other[0])
        fans = tuple(f.rekeyed(run.channels) for f in fans)
        return fans, sum(channel_cost_mm(self.regions, f, run, self.ring, self.lanes) for f in fans)

    def ranked(self, roots: tuple[str, ...]) -> Iterator[tuple[tuple[Run, ...], bool]]:
        """The ways that fit, and whether the faces stand on two edges: one row, then the two
        faces on two edges, then rows spread over several edges (the fewest first); in each
        tier the shortest channels first. The refusals of one row for all are kept in
        ``refusals`` (the first: behind the first root)."""
        for tier, split in _tiers(roots, self.lanes):
            fitting = []
            for index, runs in enumerate(tier):
                placed = [self.place(run, 0.0, split) for run in runs]
                if any(isinstance(p, Refusal) for p in placed):
                    if len(runs) == 1 and not split:
                        self.refusals += [p for p in placed if isinstance(p, Refusal)]
                    continue
                fitting.append((round(sum(p[1] for p in placed if not isinstance(p, Refusal)), 6), index, runs))
            for _cost, _index, runs in sorted(fitting, key=lambda f: f[:2]):
                yield runs, split


def _tiers(roots: tuple[str, ...], lanes: dict[str, tuple[str, ...]]) -> Iterator[tuple[list[tuple[Run, ...]], bool]]:
    """The cuts into runs to try, tier by tier, and whether the faces stand on two edges."""
    cuts: dict[int, list[tuple[Run, ...]]] = {}
    for runs in runs_of(roots, lanes):
        tier = cuts.setdefault(len(runs), [])
        if not any(set(runs) == set(seen) for seen in tier):
            tier.append(runs)
    yield cuts[1], False
    yield cuts[1], True
    for k in sorted(cuts)[1:]:
        yield cuts[k], False


def _edge_key(fan: Fan) -> tuple[float, ...]:
    """Where a row's ports stand: its mouths' edge, or its pads' edge."""
    line = fan.mouth_edge if fan.mouth_edge is not None else LineString([fan.origin, fan.point(1.0, 0.0)])
    return tuple(round(float(c), 6) for xy in line.coords for c in xy)
