"""Random, generously sized designs for property tests and the generated-design benchmark.

Three families, each drawn from a ``random.Random`` (a seeded one for the benchmark, Hypothesis's
for the tests, which shrinks a failure to a small design):

- ``chain``: a serial chain whose base is wider or narrower than link 1, with a random heading
  change and a random axis at every joint including the first, and widths that step at joints;
- ``tree``: a rectangular hub with two to four straight arms of one to three joints, each arm
  narrower than or exactly as wide as the hub side it leaves, with the hub or a stem as the base;
  about half the hub-based trees stand every arm in a corner of its hub side (the joints near
  the hub's corners), beside one free side or free piece of side for the ports;
- ``polygon``: a convex outline, or one with a rectangular notch, split by one to three oblique
  axes.

Every family also draws its pouches, gaps, seals, sensors, channel width and bond, fixtures, and
either the thesis stack or a custom one, with kerfs per material.

Sizing rule (what "generous" means here; every number below is written in the code):

- along each joint axis there is room, on both links and over the whole joint region (the
  pouch with its seal or the sensor window, whichever is longer across the gap), for the pouch
  width + 2 seals + sensor spacing + sensor width + window clearance, an edge bond at each end,
  a lane of 1.1 channel pitches per channel passing the joint, plus 3-12 mm of slack; an axis
  oblique to a link gets the extra chord its slant costs over the region's half-length;
- a link between two joints is long enough for both joint regions, the channel's run out of
  each pouch and the slant of both axes, plus 4-15 mm;
- the link that holds the ports (the base) has a straight edge behind its first joint, on the
  side the channels run along, long enough for the joint region, a staircase of one channel
  pitch per port and the ports' own length (edge: label, flare, 4 mm of mouth and a mouth's
  width; barb: both rows of pads and their labels), plus 10 mm; and it is at least as wide as
  the port pitch per port (edge: the larger of twice tube OD + face clearance, a mouth + bond,
  and a label between two channels; barb: a pad's diameter + bond) plus a mouth (or a pad)
  and 10 mm; a hub that holds the ports keeps that much straight side beside each arm (or, if
  more, the staircase and a port pitch per port with the mouths on that side itself), and a
  band of lanes (below) more, where the bundles to the other arms leave the fan's edge;
- a hub keeps beside each arm a straight piece of side as wide as the lanes of every channel
  (1.1 pitches each) and two bonds, so the bundles can run round it to the arms;
- a hub with its arms in its corners keeps that piece and 1-5 mm beside each arm, and one free
  side (with four arms: the piece of a side beyond its arm) as long as one row of every port
  with its mouths on that side, a band of lanes at each end and 5 mm.

About 30 % of the designs have barb ports, the rest edge mouths; tubes, face clearances and
barb flanges vary.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from laminate.design.port_spec import DEFAULT_SIZE_MARGIN
from laminate.design.spec import Design, design_from_data

if TYPE_CHECKING:
    from shapely.geometry import Polygon

FAMILIES = ("chain", "tree", "polygon")
# Clearance round a sensor package in its window (joint_layout.WINDOW_CLEARANCE_MM), mm.
WINDOW_MM = 0.5
# Lane width per passing channel, in channel pitches (the 2.2 mm at the default pitch).
LANE_PITCHES = 1.1
# Slack added along each axis, mm.
AXIS_SLACK_MM = (3.0, 12.0)
# Slack added to each link's length between its joint regions, mm.
LENGTH_SLACK_MM = (4.0, 15.0)
# Slack on the ports' straight edge and across the base, mm.
PORT_SLACK_MM = 10.0
# Run of a channel out of its pouch's region before it turns, mm (1 mm run plus a channel width
# and a bond, over-estimated).
RUN_OUT_MM = 4.0
# Port labels: up to three 1 mm glyphs with 0.4 mm spacing, 0.5 mm from the pad; 2 mm tall.
LABEL_MM = 3 * 1.0 + 2 * 0.4 + 0.5
LABEL_HEIGHT_MM = 2.0
# The widest weld a pouch film makes here (the TPU settings' 0.5 mm), mm.
WELD_MM = 0.5
# How far a tube goes into its mouth (ports.mouth_depth_mm's default), mm.
MOUTH_DEPTH_MM = 4.0
# Share of designs with barb ports (the rest have edge mouths).
BARB_SHARE = 0.3
# Axes are kept this far from either link (the spec refuses under 20 degrees).
MIN_AXIS_ANGLE_DEG = 30.0
# Share of hub-based trees whose arms stand in the hub's corners, beside one free side.
CORNER_HUB_SHARE = 0.5


@dataclass(frozen=True)
class _Common:
    """What every joint and the ports of one design share."""

    channel_mm: float
    bond_mm: float
    tube_od_mm: float
    pad_margin_mm: float
    sensor: dict[str, Any]
    style: str = "edge"
    face_clearance_mm: float = 1.0
    barb_flange_mm: float = 3.0

    @property
    def pitch(self) -> float:
        return self.channel_mm + self.bond_mm

    @property
    def mouth_mm(self) -> float:
        """An edge mouth's drawn width: the tube laid flat and the 0.5 mm margin, the default's
        spare on that, and a weld."""
        return (math.pi * self.tube_od_mm / 2 + 0.5) * (1 + DEFAULT_SIZE_MARGIN) + WELD_MM

    @property
    def pad_mm(self) -> float:
        """A barb pad's radius."""
        return self.barb_flange_mm / 2 + self.pad_margin_mm

    @property
    def port_pitch(self) -> float:
        """Centre to centre of neighbouring ports of one face (see laminate.ports.port_sizes)."""
        if self.style == "edge":
            labels = self.channel_mm + 2 * self.bond_mm + LABEL_HEIGHT_MM
            faces = 2 * (self.tube_od_mm + self.face_clearance_mm) * (1 + DEFAULT_SIZE_MARGIN)
            return max(faces, self.mouth_mm + self.bond_mm, labels, self.pitch)
        return max(2 * self.pad_mm + self.bond_mm, self.pitch, LABEL_HEIGHT_MM + 0.5)

    def sensor_width(self) -> float:
        return self.sensor.get("width_mm", 10.0)

    def sensor_length(self) -> float:
        return self.sensor.get("length_mm", 10.0)

    def sensor_spacing(self) -> float:
        return self.sensor.get("spacing_mm", 1.0)


@dataclass(frozen=True)
class _Joint:
    """One joint's pouch and gap, and what it needs along and across its axis."""

    data: dict[str, Any]
    group_mm: float
    """pouch + seals + sensor spacing + sensor + window, along the axis"""
    half_mm: float
    """half the joint region across the gap"""


def _common(rng: random.Random) -> _Common:
    sensor: dict[str, Any] = {}
    if rng.random() < 0.5:
        sensor = {
            "length_mm": round(rng.uniform(8.0, 11.0), 2),
            "width_mm": round(rng.uniform(7.0, 11.0), 2),
            "spacing_mm": round(rng.uniform(0.6, 1.5), 2),
        }
    return _Common(
        channel_mm=round(rng.uniform(1.05, 1.6), 2),
        bond_mm=round(rng.uniform(0.9, 1.5), 2),
        tube_od_mm=round(rng.choice([1.6, 1.6, 1.2, 2.0]), 2),
        pad_margin_mm=round(rng.uniform(0.6, 1.2), 2),
        sensor=sensor,
        style="barb" if rng.random() < BARB_SHARE else "edge",
        face_clearance_mm=round(rng.uniform(0.8, 1.5), 2),
        barb_flange_mm=round(rng.uniform(2.6, 3.4), 2),
    )


def _joint(rng: random.Random, common: _Common, name: str) -> _Joint:
    length = round(rng.uniform(6.0, 12.0), 2)
    width = round(rng.uniform(6.0, 12.0), 2)
    seal = round(rng.uniform(1.0, 2.0), 2)
    gap = round(rng.uniform(0.6, 2.0), 2)
    data = {"name": name, "gap_mm": gap, "pouch": {"length_mm": length, "width_mm": width, "seal_margin_mm": seal}}
    group = width + 2 * seal + common.sensor_spacing() + common.sensor_width() + WINDOW_MM
    half = max(length / 2 + seal, common.sensor_length() / 2 + WINDOW_MM)
    return _Joint(data, group, half)


def _axis_need_mm(rng: random.Random, common: _Common, joint: _Joint, passing: int) -> float:
    """Length along the axis the joint needs on each link (sizing rule, first item), mm."""
    lanes = LANE_PITCHES * common.pitch * passing
    return joint.group_mm + 2 * common.bond_mm + lanes + rng.uniform(*AXIS_SLACK_MM)


def _width_for(need_along_axis: float, half: float, angle_deg: float) -> float:
    """Width of a straight link whose axis crosses it at ``angle_deg`` with ``need`` mm of axis
    left over the joint region's half-length on its side (its slant costs half x cot)."""
    sin = abs(math.sin(math.radians(angle_deg)))
    cot = abs(1.0 / math.tan(math.radians(angle_deg)))
    return (need_along_axis + half * cot) * sin + 2 * half * cot * sin


def _fan_length(common: _Common, n_ports: int, half: float) -> float:
    """Straight edge the ports need behind the first joint (sizing rule, third item), mm."""
    stair = half + RUN_OUT_MM + n_ports * common.pitch + common.channel_mm / 2 + common.bond_mm
    if common.style == "edge":
        flare = max(common.mouth_mm - common.channel_mm, 0.0) / 2 / math.tan(math.radians(30.0))
        return stair + LABEL_MM + flare + MOUTH_DEPTH_MM + common.mouth_mm + PORT_SLACK_MM
    pad = common.pad_mm
    shift = max(2 * pad + common.face_clearance_mm, 2 * pad + LABEL_MM + common.bond_mm)
    return stair + 2 * pad + shift + LABEL_MM + common.bond_mm + PORT_SLACK_MM


def _side_fan_length(common: _Common, n_ports: int, half: float) -> float:
    """Straight edge the ports need when their mouths stand on it too (a hub side between two
    arms as wide as their sides leaves no next edge for them), mm."""
    stair = half + RUN_OUT_MM + n_ports * common.pitch + common.channel_mm / 2 + common.bond_mm
    if common.style == "edge":
        return stair + n_ports * common.port_pitch + common.mouth_mm + 2 * common.bond_mm + PORT_SLACK_MM
    return _fan_length(common, n_ports, half)


def _fan_width(common: _Common, n_ports: int) -> float:
    """Width across the port link the ports need (sizing rule, third item), mm."""
    if common.style == "edge":
        return n_ports * common.port_pitch + common.mouth_mm + 2 * common.bond_mm + LABEL_HEIGHT_MM + PORT_SLACK_MM
    return n_ports * common.port_pitch + 2 * common.pad_mm + PORT_SLACK_MM


def _stack(rng: random.Random) -> tuple[Any, dict[str, Any]]:
    """The thesis stack, or a custom one; and material patches with random kerfs."""
    materials: dict[str, Any] = {}
    for material in ("fr4", "silicone_adhesive", "tpu"):
        if rng.random() < 0.5:
            materials[material] = {"kerf_mm": round(rng.uniform(0.0, 0.2), 3)}
    if rng.random() < 0.6:
        return "thesis", materials
    tpu = round(rng.uniform(0.03, 0.06), 3)
    adhesive = round(rng.uniform(0.03, 0.08), 3)
    rigid = round(rng.uniform(0.2, 0.5), 3)
    layers = [{"name": "film_top", "role": "pouch", "material": "tpu", "thickness_mm": tpu, "plies": 2}]
    if rng.random() < 0.7:
        layers.append({"name": "glue_top", "role": "adhesive", "material": "silicone_adhesive", "thickness_mm": adhesive})
    layers.append({"name": "core", "role": "rigid", "material": "fr4", "thickness_mm": rigid})
    if rng.random() < 0.7:
        layers.append({"name": "glue_bottom", "role": "adhesive", "material": "silicone_adhesive", "thickness_mm": adhesive})
    layers.append({"name": "film_bottom", "role": "pouch", "material": "tpu", "thickness_mm": tpu, "plies": 2})
    return {"layers": layers}, materials


def _envelope(rng: random.Random, common: _Common, name: str, linkage: dict[str, Any]) -> dict[str, Any]:
    stack, materials = _stack(rng)
    data: dict[str, Any] = {
        "name": name,
        "stack": stack,
        "linkage": linkage,
        "channels": {"width_mm": common.channel_mm, "min_bond_mm": common.bond_mm},
        "ports": {
            "style": common.style, "tube_od_mm": common.tube_od_mm, "pad_margin_mm": common.pad_margin_mm,
            "face_clearance_mm": common.face_clearance_mm, "barb_flange_mm": common.barb_flange_mm,
        },
        "fixtures": {
            "moat_mm": round(rng.uniform(1.5, 3.0), 2),
            "bridge_width_mm": round(rng.uniform(0.8, 1.5), 2),
            "frame_margin_mm": round(rng.uniform(8.0, 15.0), 2),
        },
    }
    if materials:
        data["materials"] = materials
    if common.sensor:
        data["sensor"] = common.sensor
    return data


# --- chains ---------------------------------------------------------------------------------


def random_chain(rng: random.Random, name: str = "gen_chain") -> dict[str, Any]:
    """A serial chain with a heading change and an axis of its own at every joint."""
    common = _common(rng)
    n = rng.randint(1, 6)
    joints = [_joint(rng, common, f"j{i + 1}") for i in range(n)]
    headings, axes = [], []
    total = 0.0
    for _ in range(n):
        heading = rng.uniform(-40.0, 40.0) if rng.random() < 0.7 else 0.0
        if abs(total + heading) > 80.0:
            heading = -heading
        total += heading
        headings.append(round(heading, 2))
        spread = 90.0 - abs(heading) / 2.0 - MIN_AXIS_ANGLE_DEG
        axes.append(None if rng.random() < 0.3 else round(90.0 + heading / 2.0 + rng.uniform(-spread, spread), 2))
    # angle of joint k's axis to the link before it and the link after it
    before = [a if a is not None else 90.0 + h / 2.0 for a, h in zip(axes, headings, strict=True)]
    after = [b - h for b, h in zip(before, headings, strict=True)]
    widths = [0.0] * (n + 1)
    for k, joint in enumerate(joints):
        need = _axis_need_mm(rng, common, joint, n - 1 - k)
        widths[k] = max(widths[k], _width_for(need, joint.half_mm, before[k]))
        widths[k + 1] = max(widths[k + 1], _width_for(need, joint.half_mm, after[k]))
    widths[0] = max(widths[0], _fan_width(common, n))
    widths = [round(w + (rng.uniform(0.0, 8.0) if rng.random() < 0.7 else 0.0), 2) for w in widths]
    lengths = []
    for k in range(n + 1):
        slants = 0.0
        if k > 0:
            slants += widths[k] / 2 / abs(math.tan(math.radians(after[k - 1]))) + joints[k - 1].half_mm + RUN_OUT_MM
        if k < n:
            slants += widths[k] / 2 / abs(math.tan(math.radians(before[k]))) + joints[k].half_mm + RUN_OUT_MM
        if k == 0:
            slants += _fan_length(common, n, joints[0].half_mm)
        lengths.append(round(slants + rng.uniform(*LENGTH_SLACK_MM), 2))
    links = []
    for k, joint in enumerate(joints):
        jdata = dict(joint.data)
        if axes[k] is not None:
            jdata["axis_deg"] = axes[k]
        link: dict[str, Any] = {"name": f"link{k + 1}", "length_mm": lengths[k + 1], "width_mm": widths[k + 1], "joint": jdata}
        if headings[k]:
            link["heading_deg"] = headings[k]
        links.append(link)
    chain = {"base": {"name": "base", "length_mm": lengths[0], "width_mm": widths[0]}, "links": links}
    return _envelope(rng, common, name, {"chain": chain})


# --- outline helpers ------------------------------------------------------------------------


def _outline_joint(joint: _Joint, a: tuple[float, float], b: tuple[float, float]) -> dict[str, Any]:
    return {**joint.data, "axis": {"from_mm": [round(a[0], 4), round(a[1], 4)], "to_mm": [round(b[0], 4), round(b[1], 4)]}}


def _ring(points: list[tuple[float, float]]) -> list[list[float]]:
    return [[round(x, 4), round(y, 4)] for x, y in points]


def _union_points(polygons: list[list[tuple[float, float]]]) -> list[tuple[float, float]]:
    """The boundary of the union of rectangles that meet edge to edge, without repeats."""
    import shapely
    from shapely.geometry import Polygon

    merged = shapely.union_all([Polygon(p) for p in polygons], grid_size=1e-6)
    merged = shapely.simplify(merged, 0.0)
    assert isinstance(merged, Polygon), "generated pieces do not make one outline"
    return [(float(x), float(y)) for x, y in list(merged.exterior.coords)[:-1]]


# --- trees ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Arm:
    side: int
    """0 +x, 1 +y, 2 -x, 3 -y"""
    width: float
    offset: float
    """centre of the arm along its side, from the side's middle"""
    joints: tuple[_Joint, ...]
    distances: tuple[float, ...]
    """each joint's distance from the hub side along the arm"""
    tilts: tuple[float, ...]
    """each axis's angle from square across the arm, degrees"""
    length: float


def _frame(side: int) -> tuple[tuple[float, float], tuple[float, float]]:
    """Outward direction of a hub side and the direction along it (left of outward)."""
    out = [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)][side]
    return out, (-out[1], out[0])


def random_tree(rng: random.Random, name: str = "gen_tree", corner: bool | None = None, n_arms: int | None = None) -> dict:
    """A hub with arms on two to four sides (``n_arms``, default drawn), the hub or a one-joint
    stem as base; about half the hub-based ones (all with ``corner``, none with ``corner=False``)
    with their arms in the hub's corners beside a free side."""
    common = _common(rng)
    n_arms = n_arms or rng.randint(2, 4)
    sides = sorted(rng.sample(range(4), n_arms))
    stem_base = False if corner else rng.random() < 0.4
    stem_side = rng.choice(sides) if stem_base else None
    arm_joints: dict[int, list[_Joint]] = {}
    count = 0
    for side in sides:
        k = 1 if side == stem_side else rng.randint(1, 3)
        arm_joints[side] = [_joint(rng, common, f"j{count + i + 1}") for i in range(k)]
        count += k
    arms_spec = {side: _arm_spec(rng, common, arm_joints[side], count, side == stem_side) for side in sides}
    # beside each arm a band of lanes for every channel, which may run round the hub
    band = LANE_PITCHES * common.pitch * count + 2 * common.bond_mm
    half = max(j.half_mm for s in sides for j in arm_joints[s])
    if not stem_base and (rng.random() < CORNER_HUB_SHARE if corner is None else corner):
        hub_w, hub_h, places = _corner_hub(rng, common, arms_spec, count, band, half)
    else:
        hub_w, hub_h, places = _roomy_hub(rng, common, arms_spec, count, band, half, stem_base)
    arms = [_arm(rng, common, side, arms_spec[side], places[side], side == stem_side, count) for side in sides]
    return _tree_data(rng, common, name, hub_w, hub_h, arms, stem_side)


def _arm_spec(rng: random.Random, common: _Common, joints: list[_Joint], n_total: int, stem: bool) -> dict[str, Any]:
    """An arm's joints, the tilts of their axes and the width they need (sizing rule)."""
    tilts = [round(rng.uniform(-25.0, 25.0), 2) if rng.random() < 0.6 else 0.0 for _ in joints]
    width = 0.0
    for i, joint in enumerate(joints):
        # the stem joint carries every other channel; an arm joint those further out on its arm
        passing = n_total - 1 if stem else len(joints) - 1 - i
        need = _axis_need_mm(rng, common, joint, passing)
        width = max(width, _width_for(need, joint.half_mm, 90.0 + tilts[i]))
    if stem:
        width = max(width, _fan_width(common, n_total))
    return {"joints": joints, "tilts": tilts, "width": width + rng.uniform(0.0, 6.0)}


def _roomy_hub(rng: random.Random, common: _Common, arms_spec: dict[int, dict[str, Any]], n_total: int, band: float,
               half: float, stem_base: bool) -> tuple[float, float, dict[int, tuple[float, float]]]:
    """A hub whose every side holds its arm and, with the hub as base, a port fan beside it (one
    fan holds every channel; its mouths or pads stand on a straight piece of a hub side); each
    arm's (width, offset)."""
    fan = max(_fan_length(common, n_total, half), _side_fan_length(common, n_total, half))
    # (the bundles to the other arms leave the fan's edge below the nearest joint: a band more)
    fan = max(fan + band, _fan_width(common, n_total))
    side_len = {}
    for axis in (0, 1):  # sides 0/2 run along y, sides 1/3 along x
        widest = max([arms_spec[s]["width"] for s in arms_spec if s % 2 == axis] + [0.0])
        side_len[axis] = widest + 2 * max(band, 0.0 if stem_base else fan) + 10.0 + rng.uniform(0.0, 10.0)
    hub_w, hub_h = side_len[1], side_len[0]  # x extent = length of sides 1/3
    places = {}
    roomy = None if stem_base else rng.choice(sorted(arms_spec))
    for side, spec in arms_spec.items():
        length_of_side = hub_h if side % 2 == 0 else hub_w
        # with the hub as base, one arm (at least) leaves straight hub side for the ports' fan
        narrower = rng.random() < 0.6 or stem_base or side == roomy
        width = min(spec["width"], length_of_side) if narrower else length_of_side
        room = (length_of_side - width) / 2
        if not stem_base:  # keep a straight piece of the side for the fan on either side of the arm
            room = max(0.0, room - fan - 5.0)
        places[side] = (width, rng.uniform(-room, room) * 0.5 if narrower else 0.0)
    return hub_w, hub_h, places


def _corner_hub(rng: random.Random, common: _Common, arms_spec: dict[int, dict[str, Any]], n_total: int, band: float,
                half: float) -> tuple[float, float, dict[int, tuple[float, float]]]:
    """A hub (the base) with each arm in a corner of its side and one free side (or piece of
    side) for one row of every port (sizing rule, last item). Each arm's (width, offset)."""
    sides = sorted(arms_spec)
    free = rng.choice([s for s in range(4) if s not in sides] or sides)
    row = _side_fan_length(common, n_total, half) + 2 * band + 5.0
    pieces = {s: band + rng.uniform(1.0, 5.0) for s in sides}
    need = {s: arms_spec[s]["width"] + 2 * pieces[s] for s in sides}
    need[free] = need.get(free, 0.0) - (pieces[free] if free in sides else 0.0) + row
    side_len = [max(max([v for s, v in need.items() if s % 2 == axis] + [0.0]) + rng.uniform(0.0, 8.0),
                    _fan_width(common, n_total)) for axis in (0, 1)]  # sides 0/2 run along y, 1/3 along x
    places = {s: (arms_spec[s]["width"], rng.choice((-1.0, 1.0)) * (side_len[s % 2] / 2 - pieces[s] - arms_spec[s]["width"] / 2))
              for s in sides}  # each arm in one corner of its side, drawn
    return side_len[1], side_len[0], places


def _arm(rng: random.Random, common: _Common, side: int, spec: dict[str, Any], place: tuple[float, float], stem: bool,
         n_total: int) -> _Arm:
    """An arm of the given (width, offset): each joint's distance from the hub side, its tip."""
    width, offset = place
    distances, at = [], 0.0
    for i, joint in enumerate(spec["joints"]):
        slant = width / 2 * abs(math.tan(math.radians(spec["tilts"][i])))
        if i == 0:
            # the first joint sits close to the hub, where the arm leaves it (9-13 mm is
            # where issue 10 saw channels turn back), or further out
            at = joint.half_mm + slant + rng.uniform(1.0, 8.0)
            if stem:
                at = joint.half_mm + slant + RUN_OUT_MM + rng.uniform(2.0, 8.0)
        else:
            prev = spec["joints"][i - 1]
            prev_slant = width / 2 * abs(math.tan(math.radians(spec["tilts"][i - 1])))
            at += prev.half_mm + joint.half_mm + 2 * RUN_OUT_MM + slant + prev_slant + rng.uniform(*LENGTH_SLACK_MM)
        distances.append(at)
    last = spec["joints"][-1]
    tip = last.half_mm + width / 2 * abs(math.tan(math.radians(spec["tilts"][-1]))) + rng.uniform(*LENGTH_SLACK_MM)
    if stem:
        tip += _fan_length(common, n_total, last.half_mm)
    return _Arm(side, width, offset, tuple(spec["joints"]), tuple(distances), tuple(spec["tilts"]), distances[-1] + tip)


def _tree_data(rng: random.Random, common: _Common, name: str, hub_w: float, hub_h: float, arms: list[_Arm],
               stem_side: int | None) -> dict[str, Any]:
    hx, hy = hub_w / 2, hub_h / 2
    rects = [[(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]]
    links = [{"name": "hub", "at_mm": [0.0, 0.0]}]
    joints = []
    base = "hub"
    for arm in arms:
        out, along = _frame(arm.side)
        half_side = hx if arm.side % 2 == 0 else hy
        root = (out[0] * half_side + along[0] * arm.offset, out[1] * half_side + along[1] * arm.offset)

        def at(u: float, v: float, root: tuple[float, float] = root, out: tuple[float, float] = out,
               along: tuple[float, float] = along) -> tuple[float, float]:
            return (root[0] + out[0] * u + along[0] * v, root[1] + out[1] * u + along[1] * v)

        w = arm.width / 2
        rects.append([at(0, -w), at(arm.length, -w), at(arm.length, w), at(0, w)])
        marks = list(arm.distances) + [arm.length]
        for i, (joint, d, tilt) in enumerate(zip(arm.joints, arm.distances, arm.tilts, strict=True)):
            lean = w * math.tan(math.radians(tilt))
            joints.append(_outline_joint(joint, at(d - lean, -w), at(d + lean, w)))
            mid = (d + marks[i + 1]) / 2
            link = "stem" if arm.side == stem_side else f"arm{arm.side}_{i + 1}"
            links.append({"name": link, "at_mm": [round(c, 4) for c in at(mid, 0.0)]})
        if arm.side == stem_side:
            base = "stem"
    outline = {"points_mm": _ring(_union_points(rects)), "links": links, "base": base, "joints": joints}
    return _envelope(rng, common, name, {"outline": outline})


# --- polygons -------------------------------------------------------------------------------


def random_polygon(rng: random.Random, name: str = "gen_polygon") -> dict[str, Any]:
    """A convex outline (or one with a notch) along x, split by oblique axes, base at the left."""
    common = _common(rng)
    n = rng.randint(1, 3)
    joints = [_joint(rng, common, f"j{i + 1}") for i in range(n)]
    tilts = [round(rng.uniform(-25.0, 25.0), 2) for _ in range(n)]
    width = 0.0
    for k, joint in enumerate(joints):
        need = _axis_need_mm(rng, common, joint, n - 1 - k)
        width = max(width, _width_for(need, joint.half_mm, 90.0 + tilts[k]))
    width = max(width, _fan_width(common, n)) + rng.uniform(2.0, 10.0)
    bulge = rng.uniform(0.0, 0.12) * width
    w = width / 2
    xs = []
    x = _fan_length(common, n, joints[0].half_mm) + w * abs(math.tan(math.radians(tilts[0]))) + rng.uniform(*LENGTH_SLACK_MM)
    for k, joint in enumerate(joints):
        xs.append(x)
        slant = (w + bulge) * abs(math.tan(math.radians(tilts[k])))
        nxt = joints[k + 1] if k + 1 < n else None
        x += joint.half_mm + slant + RUN_OUT_MM + rng.uniform(*LENGTH_SLACK_MM)
        if nxt is not None:
            x += nxt.half_mm + (w + bulge) * abs(math.tan(math.radians(tilts[k + 1]))) + RUN_OUT_MM
    length = x + 5.0
    base_end = xs[0] - joints[0].half_mm - RUN_OUT_MM
    # convex: the base's straight corners, then outward bulges on both long sides past the base
    top = [(0.0, w), (base_end, w)]
    bottom = [(0.0, -w), (base_end, -w)]
    for f in sorted(rng.uniform(0.15, 0.95) for _ in range(rng.randint(0, 3))):
        px = base_end + f * (length - base_end)
        top.append((px, w + bulge * math.sin(math.pi * f)))
        bottom.append((px, -w - bulge * math.sin(math.pi * f)))
    top.append((length, w))
    bottom.append((length, -w))
    import shapely
    from shapely.geometry import MultiPoint, Polygon

    hull = shapely.convex_hull(MultiPoint(top + bottom))
    notch = None
    if rng.random() < 0.5:
        notch = _notch(rng, common, joints, xs, tilts, w, bulge, length)
    outline = hull if notch is None else hull.difference(notch)
    outline = shapely.simplify(shapely.set_precision(outline, 1e-4), 0.0)
    assert isinstance(outline, Polygon)
    points = [(float(px), float(py)) for px, py in list(outline.exterior.coords)[:-1]]
    joints_data = []
    links = [{"name": "base", "at_mm": [round(base_end / 2, 4), 0.0]}]
    bounds = [xs[k] for k in range(n)] + [length]
    for k, joint in enumerate(joints):
        lean = (w + bulge + 2.0) * math.tan(math.radians(tilts[k]))
        joints_data.append(_outline_joint(joint, (xs[k] - lean / 4, -(w + bulge + 2.0) / 4),
                                          (xs[k] + lean / 4, (w + bulge + 2.0) / 4)))
        links.append({"name": f"link{k + 1}", "at_mm": [round((bounds[k] + bounds[k + 1]) / 2, 4), 0.0]})
    linkage = {"outline": {"points_mm": _ring(points), "links": links, "base": "base", "joints": joints_data}}
    return _envelope(rng, common, name, linkage)


def _notch(rng: random.Random, common: _Common, joints: list[_Joint], xs: list[float], tilts: list[float], w: float,
           bulge: float, length: float) -> Polygon | None:
    """A rectangular notch from one long side, between two joint regions (or past the last),
    shallow enough to leave the channels passing there their lanes (sizing rule), or None."""
    import shapely

    n = len(joints)
    k = rng.randrange(n)
    x0 = xs[k] + joints[k].half_mm + RUN_OUT_MM + (w + bulge) * abs(math.tan(math.radians(tilts[k]))) + 2.0
    x1 = length - 2.0
    passing = 0
    if k + 1 < n:
        x1 = xs[k + 1] - joints[k + 1].half_mm - RUN_OUT_MM - (w + bulge) * abs(math.tan(math.radians(tilts[k + 1]))) - 2.0
        passing = n - 1 - k
    wide = rng.uniform(2.0, 6.0)
    if x0 + wide > x1:
        return None
    lanes = 2 * common.bond_mm + LANE_PITCHES * common.pitch * passing + 3.0
    depth = min(rng.uniform(0.1, 0.3) * 2 * w, 2 * w - lanes)
    if depth <= 0.5:
        return None
    if rng.random() < 0.5:
        return shapely.box(x0, w - depth, x0 + wide, w + bulge + 1.0)
    return shapely.box(x0, -w - bulge - 1.0, x0 + wide, -w + depth)


# --- entry points ---------------------------------------------------------------------------


GENERATORS = {"chain": random_chain, "tree": random_tree, "polygon": random_polygon}


def random_design_data(rng: random.Random, family: str | None = None) -> dict[str, Any]:
    """The YAML data of one random design of ``family`` (drawn from ``rng`` when None)."""
    family = family or rng.choice(FAMILIES)
    return GENERATORS[family](rng, name=f"gen_{family}")


def random_design(rng: random.Random, family: str | None = None) -> Design:
    data = random_design_data(rng, family)
    return design_from_data(data, f"<{data['name']}>")
