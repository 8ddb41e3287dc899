"""The rules' machinery (results, measures, the shared context, widths by opening) and the rules
about cuts, webs, holes, placement, bridges, adhesive, alignment and connection; the weld-aware
rules are in :mod:`laminate.rules.welds`.

Every rule measures the nominal geometry (what the part is meant to be, before kerf
compensation). A value below its limit (above, for rules whose limit is a most) fails; a value
within ``WARN_FRACTION`` of a non-zero limit warns.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import shapely
from shapely.geometry import Point, Polygon
from shapely.geometry.base import BaseGeometry

from laminate.design.stack import Layer, MaterialRules
from laminate.layout.base.shapes import polygons
from laminate.layout.layers.bridges import links_held, moat_outer
from laminate.layout.layers.paths import Laminate
from laminate.rules.widths import WIDTH_CAP_FACTOR, narrowest_widths, thin_spot, width_resolution

Status = Literal["pass", "warn", "fail"]

# Values this close above a limit (as a fraction of it) are reported as warnings.
WARN_FRACTION = 0.1
# A sensor package strains with the joint only if it is bonded a few millimetres onto each link;
# the thesis's 10 mm package over a 1.5 mm gap has 4.25 mm on each side. 2 mm is the assumption.
SENSOR_MIN_ON_LINK_MM = 2.0
AREA_TOL_MM2 = 1e-6
MAX_MARKERS_PER_RULE = 200


@dataclass(frozen=True)
class RuleResult:
    """The verdict of one rule: its worst measured value against its limit."""

    rule: str
    status: Status
    value: float | None
    """the worst measurement (mm, mm^2 or a count; see the rule), None if nothing to measure"""
    limit: float | None
    where: str
    message: str
    markers: tuple[Polygon, ...] = ()
    """one small shape at each violation, for the preview's DRC layer"""

    def as_dict(self) -> dict:
        return {
            "rule": self.rule,
            "status": self.status,
            "value": None if self.value is None else round(self.value, 6),
            "limit": None if self.limit is None else round(self.limit, 6),
            "where": self.where,
            "message": self.message,
        }


@dataclass(frozen=True)
class _Measure:
    value: float
    limit: float
    where_text: str | Callable[[], str]
    """text, or a function making it (only called for the reported measurement)"""
    at: tuple[float, float] | None = None
    tol: float = 0.0
    """how far the measurement may be off (a width by bisection): a value this close passes"""

    @property
    def where(self) -> str:
        return self.where_text if isinstance(self.where_text, str) else self.where_text()


@dataclass
class _Rule:
    name: str
    describe: str
    unit: str
    at_most: bool = False
    warn: bool = True
    """whether values just past the limit warn (not for counts)"""
    measures: list[_Measure] = field(default_factory=list)

    def add(self, value: float, limit: float, where: str | Callable[[], str], at: tuple[float, float] | None = None,
            tol: float = 0.0) -> None:
        self.measures.append(_Measure(float(value), float(limit), where, at, tol))

    def result(self, empty: str) -> RuleResult:
        if not self.measures:
            return RuleResult(self.name, "pass", None, None, empty, f"{self.describe}: {empty}")
        sign = -1.0 if self.at_most else 1.0
        worst = min(self.measures, key=lambda m: (round(sign * (m.value - m.limit), 9), m.at or (0.0, 0.0)))
        failing = [m for m in self.measures if _fails(m, self.at_most)]
        if failing:
            status: Status = "fail"
        elif self.warn and not self.at_most and worst.limit > 0 and worst.value < worst.limit * (1 + WARN_FRACTION):
            status = "warn"
        else:
            status = "pass"
        relation = "at most" if self.at_most else "at least"
        message = (
            f"{self.describe}: {_fmt(worst.value)}{self.unit} where {relation} {_fmt(worst.limit)}{self.unit} is needed"
            + (f" ({len(failing)} violation(s))" if failing else "")
        )
        markers = tuple(
            Point(m.at).buffer(1.0, quad_segs=8) for m in failing[:MAX_MARKERS_PER_RULE] if m.at is not None
        )
        return RuleResult(self.name, status, worst.value, worst.limit, worst.where, message, markers)


def _fails(m: _Measure, at_most: bool) -> bool:
    eps = max(1e-9 * max(1.0, abs(m.limit)), m.tol)
    return m.value > m.limit + eps if at_most else m.value < m.limit - eps


def _fmt(value: float) -> str:
    return f"{value:.3f}".rstrip("0").rstrip(".") if abs(value) < 1e6 else f"{value:.3g}"


RULES: dict[str, str] = {
    "min_cut_feature": "narrowest region cut out of any layer (gap, moat, window, cut-out, hole)",
    "min_web": "narrowest material left between cuts in the released part, per layer",
    "min_bond": "clear film between each pouch's seal welds and the welds of other pouches and windows",
    "min_channel_width": "narrowest channel passage (drawn width less the weld width)",
    "channel_clearance": "clear film between each channel's and port's welds and those of other channels, pouches, "
                         "windows and holes",
    "release_clearance": "clear film between every pouch or channel weld and the melt of the release cut "
                         "(a channel's own mouth exempt)",
    "seal_lines": "each pouch's seal welds inside its seal margin, and the clear film between double seal lines",
    "hole_edge_clearance": "material from each alignment hole to the sheet edge and the moat",
    "pouch_within_link": "each pouch with its seal inside its own two links and their gap",
    "sensor_in_joint": "each sensor pad inside the part and bonded onto both links of its joint",
    "bridges": "bridges per link that join it to the frame across the moat, each as wide as a web",
    "adhesive_clear_of_pouches": "adhesive inside any pouch's inflating region",
    "alignment_asymmetry": "how far the alignment holes move under the sheet's flips and turns",
    "channels_connected": "pouches not joined to exactly their own port on each face, on the port link, and nothing else",
    "mouth_width": "open width of each edge mouth where it is cut open on the part edge, for the tube laid flat between "
                   "two free plies, each draping half its circumference (pi OD / 2 + mouth_margin_mm)",
    "port_separation": "each top-face port from the nearest bottom-face port, centre to centre",
    "barb_land": "film between each barb hole's edge and its pad's weld",
    "plies_free_at_ports": "adhesive under any port's tube zone (a mouth's insertion depth by its width and welds, "
                           "a barb pad and its weld), where both plies must be free round the tube",
}



# --- shared context -------------------------------------------------------------------------


class _Context:
    """What several rules need, computed once."""

    def __init__(self, laminate: Laminate):
        self.lam = laminate
        self.design = laminate.design
        self.linkage = laminate.linkage
        self.outline = laminate.linkage.outline
        self.rigid = next(layer for layer in self.design.layers if layer.role == "rigid")
        self.pouch_layers = [layer for layer in self.design.layers if layer.role == "pouch"]
        self.systems = {
            (c.joint, c.face): shapely.union_all([laminate.layouts[c.joint].pouch_bonds[c.face], c.polygon, c.port])
            for c in laminate.channels
        }
        """(joint, face) -> the region its bond path encloses: the pouch (inside its seal path), its channel and
        port on that face"""
        self._links = shapely.STRtree([link.polygon for link in self.linkage.links])
        self.memo: dict[str, Any] = {}
        """results several rules share, measured once (see laminate.rules.welds)"""

    def rules_of(self, layer: Layer) -> MaterialRules:
        return self.design.material_of(layer).rules

    def near(self, point: tuple[float, float]) -> str:
        """Where a point is: its link, and the joint whose axis is nearest if within reach."""
        p = Point(point)
        index = int(self._links.query_nearest(p)[0])
        link = self.linkage.links[index].name
        text = f"link {link!r}"
        if self.linkage.joints:
            joint = min(self.linkage.joints, key=lambda j: (j.chord.distance(p), j.name))
            if joint.chord.distance(p) < 2.0 * joint.spec.pouch.length_mm + 10.0:
                text += f" by joint {joint.name!r}"
        return f"{text} at ({point[0]:.2f}, {point[1]:.2f}) mm"


# --- width rules (the measurement: laminate.rules.widths) ---------------------------------


def _width_rule(ctx: _Context, rule: _Rule, per_layer: Callable[[Layer], tuple[list[BaseGeometry], float, str]]) -> None:
    measured: dict[tuple[bytes, float], np.ndarray] = {}  # layers of one plan share their widths
    for layer in ctx.design.layers:
        shapes, limit, what = per_layer(layer)
        cap = WIDTH_CAP_FACTOR * limit
        parts = [p for s in shapes for p in polygons(s) if p.area > AREA_TOL_MM2]
        if not parts:
            continue
        key = (shapely.to_wkb(shapely.normalize(shapely.multipolygons(parts))), limit)
        if key not in measured:
            measured[key] = narrowest_widths(parts, cap)
        widths = measured[key]
        if widths.min() >= cap:
            what += f" (every part at least {cap:g} mm wide; wider is not resolved)"
        for part, width in zip(parts, widths, strict=True):
            if width < limit * (1 + WARN_FRACTION):
                at = thin_spot(part, min(limit, width * 1.02 + 1e-6) if width < limit else width * 1.02 + 1e-6)
            else:
                at = None
            where = f"layer {layer.name}: {what}" + (f", {ctx.near(at)}" if at else "")
            rule.add(width, limit, where, at, width_resolution(cap))


# --- the rules ------------------------------------------------------------------------------


def _min_cut_feature(ctx: _Context) -> RuleResult:
    rule = _Rule("min_cut_feature", RULES["min_cut_feature"], " mm")

    def per_layer(layer: Layer) -> tuple[list[BaseGeometry], float, str]:
        material = ctx.design.material_of(layer)
        # a cut narrower than the kerf cannot be made at all, whatever the table says
        limit = max(material.rules.min_cut_feature_mm, material.kerf_mm)
        return [ctx.lam.removed[layer.name]], limit, "cut region"

    _width_rule(ctx, rule, per_layer)
    for layer in ctx.design.layers:
        material = ctx.design.material_of(layer)
        limit = max(material.rules.min_cut_feature_mm, material.kerf_mm)
        for hole in ctx.lam.holes:
            rule.add(2 * hole.radius_mm, limit,
                     f"layer {layer.name}: alignment hole at ({hole.centre[0]:.2f}, {hole.centre[1]:.2f}) mm", hole.centre)
    return rule.result("nothing is cut")


def _min_web(ctx: _Context) -> RuleResult:
    rule = _Rule("min_web", RULES["min_web"], " mm")
    _width_rule(ctx, rule, lambda layer: ([ctx.lam.material[layer.name]], ctx.rules_of(layer).min_web_mm, "part material"))
    return rule.result("no material")

def _hole_edge(ctx: _Context) -> RuleResult:
    rule = _Rule("hole_edge_clearance", RULES["hole_edge_clearance"], " mm")
    sheet_edge = ctx.lam.sheet.exterior
    moat = moat_outer(ctx.design, ctx.outline)
    for layer in ctx.design.layers:
        limit = ctx.rules_of(layer).hole_edge_mm
        for i, hole in enumerate(ctx.lam.holes, start=1):
            centre = Point(hole.centre)
            to_edge = sheet_edge.distance(centre) - hole.radius_mm
            to_moat = moat.distance(centre) - hole.radius_mm
            value, what = (to_edge, "sheet edge") if to_edge <= to_moat else (to_moat, "moat")
            rule.add(value, limit, f"layer {layer.name}: alignment hole {i} at ({hole.centre[0]:.2f}, {hole.centre[1]:.2f}) mm "
                     f"to the {what}", hole.centre)
    return rule.result("no holes")


def _pouch_within_link(ctx: _Context) -> RuleResult:
    rule = _Rule("pouch_within_link", RULES["pouch_within_link"], " mm")
    for joint in ctx.linkage.joints:
        layout = ctx.lam.layouts[joint.name]
        allowed = shapely.union_all([
            ctx.linkage.link(joint.parent).polygon,
            ctx.linkage.link(joint.child).polygon,
            joint.gap.intersection(ctx.outline),
        ]).buffer(1e-7)
        footprint = layout.pouch_footprint
        outside = footprint.difference(allowed)
        if outside.area > AREA_TOL_MM2:
            coords = shapely.points(shapely.get_coordinates(outside))
            value = -float(np.max(shapely.distance(coords, allowed)))
            spot = outside.representative_point()
            rule.add(value, 0.0, f"pouch of joint {joint.name!r}, {ctx.near((spot.x, spot.y))}", (spot.x, spot.y))
        else:
            clear = float(footprint.distance(allowed.boundary))
            rule.add(clear, 0.0, f"pouch of joint {joint.name!r}")
    return rule.result("no pouches")


def _sensor_in_joint(ctx: _Context) -> RuleResult:
    rule = _Rule("sensor_in_joint", RULES["sensor_in_joint"], " mm")
    for (name, face), pad in sorted(ctx.lam.sensor_pads.items()):
        joint = ctx.linkage.joint(name)
        where = f"sensor pad of joint {name!r} ({face})"
        outside = pad.difference(ctx.outline)
        if outside.area > AREA_TOL_MM2:
            coords = shapely.points(shapely.get_coordinates(outside))
            spot = outside.representative_point()
            rule.add(-float(np.max(shapely.distance(coords, ctx.outline))), SENSOR_MIN_ON_LINK_MM, where + " leaves the part",
                     (spot.x, spot.y))
            continue
        on = []
        for link in (joint.parent, joint.child):
            piece = pad.intersection(ctx.linkage.link(link).polygon)
            if piece.is_empty:
                on.append(0.0)
                continue
            ts = [joint.to_local(c)[1] for c in shapely.get_coordinates(piece)]
            on.append(max(ts) - min(ts))
        value = min(on)
        c = pad.centroid
        rule.add(value, SENSOR_MIN_ON_LINK_MM, where + f": {on[0]:.2f} mm on {joint.parent!r}, {on[1]:.2f} mm on {joint.child!r}",
                 (c.x, c.y))
    return rule.result("no sensors")


def _bridges(ctx: _Context) -> RuleResult:
    """Per link, how many of its bridges really join it to the frame (see laminate.layout.layers.bridges)."""
    rule = _Rule("bridges", RULES["bridges"], "", warn=False)
    web = ctx.rules_of(ctx.rigid).min_web_mm
    want = ctx.design.fixtures.bridges_per_link

    def widths_of(tabs: Sequence[BaseGeometry]) -> Sequence[float]:
        return list(narrowest_widths(tabs, WIDTH_CAP_FACTOR * web))

    held = links_held(ctx.design, ctx.linkage, ctx.lam.bridges, ctx.lam.removed[ctx.rigid.name], ctx.lam.sheet, widths_of, web)
    for name, count, notes in held:
        point = ctx.linkage.link(name).polygon.representative_point()
        text = f"link {name!r}: {count} of {want} bridge(s) join it to the frame" + (f" ({'; '.join(notes)})" if notes else "")
        rule.add(float(count), float(want), text, (point.x, point.y) if count < want else None)
    return rule.result("no links")


def _adhesive(ctx: _Context) -> RuleResult:
    rule = _Rule("adhesive_clear_of_pouches", RULES["adhesive_clear_of_pouches"], " mm^2", at_most=True)
    for layer in ctx.design.layers:
        if layer.role != "adhesive":
            continue
        material = ctx.lam.material[layer.name]
        for name, layout in sorted(ctx.lam.layouts.items()):
            glued = material.intersection(layout.pouch_interior)
            area = float(glued.area) if glued.area > AREA_TOL_MM2 else 0.0
            at = None
            if area:
                spot = glued.representative_point()
                at = (spot.x, spot.y)
            rule.add(area, 0.0, f"layer {layer.name}: pouch of joint {name!r}", at)
    return rule.result("no adhesive layer")


def _alignment(ctx: _Context) -> RuleResult:
    rule = _Rule("alignment_asymmetry", RULES["alignment_asymmetry"], " mm")
    holes = ctx.lam.holes
    if not holes:
        return rule.result("no alignment holes")
    minx, miny, maxx, maxy = ctx.lam.sheet.bounds
    cx, cy = (minx + maxx) / 2.0, (miny + maxy) / 2.0
    moves: dict[str, Callable[[float, float], tuple[float, float]]] = {
        "flipped left-right": lambda x, y: (2 * cx - x, y),
        "flipped top-bottom": lambda x, y: (x, 2 * cy - y),
        "turned 180 deg": lambda x, y: (2 * cx - x, 2 * cy - y),
    }
    if math.isclose(maxx - minx, maxy - miny, rel_tol=1e-9):
        moves.update({
            "turned 90 deg": lambda x, y: (cx - (y - cy), cy + (x - cx)),
            "turned 270 deg": lambda x, y: (cx + (y - cy), cy - (x - cx)),
            "flipped on a diagonal": lambda x, y: (cx + (y - cy), cy + (x - cx)),
            "flipped on the other diagonal": lambda x, y: (cx - (y - cy), cy - (x - cx)),
        })
    centres = [h.centre for h in holes]
    limit = min(2 * h.radius_mm for h in holes)
    for what, move in moves.items():
        # a layer goes on the pins only if every moved hole lands on some hole
        worst = max(min(math.dist(move(*c), d) for d in centres) for c in centres)
        rule.add(worst, limit, f"a layer {what}: its holes land {worst:.2f} mm from the pins", ((minx + maxx) / 2, maxy))
    return rule.result("no holes")


def _connected(ctx: _Context) -> RuleResult:
    """On each face: every pouch joined to exactly its own port, on the port link, and to
    nothing else."""
    rule = _Rule("channels_connected", RULES["channels_connected"], "", at_most=True)
    port_link = ctx.design.port_link
    link = ctx.linkage.link(port_link).polygon.buffer(1e-7)
    bad = 0
    worst_where, at = "every pouch has its own port", None
    for face in ("top", "bottom"):
        channels = list(ctx.lam.channels_on(face))
        names = [c.joint for c in channels]
        if set(names) != set(ctx.lam.layouts):
            missing = sorted(set(ctx.lam.layouts) - set(names))
            bad += len(missing)
            worst_where = f"{face} face: pouches without a channel: {', '.join(missing)}"
        systems = [ctx.systems[(c.joint, face)] for c in channels]
        tree = shapely.STRtree(systems) if systems else None
        ports = [Point(c.port_centre) for c in channels]
        for i, c in enumerate(channels):
            system = systems[i]
            problems = []
            if not isinstance(system, Polygon):
                problems.append("pouch, channel and port are not one region")
            holding = [j for j, p in enumerate(ports) if system.covers(p)]
            if holding != [i]:
                problems.append(f"its region holds {len(holding)} port(s)")
            assert tree is not None  # built whenever there are channels
            touching = [int(j) for j in tree.query(system, predicate="intersects") if int(j) != i]
            if touching:
                problems.append(f"it touches the channel of {', '.join(repr(names[j]) for j in touching)}")
            if not link.covers(c.port.intersection(ctx.outline)):
                problems.append(f"its port is not on the port link {port_link!r}")
            if problems:
                bad += 1
                worst_where = f"joint {c.joint!r} ({face}): " + "; ".join(problems)
                at = c.port_centre
    rule.add(float(bad), 0.0, worst_where, at)
    return rule.result("no pouches")
