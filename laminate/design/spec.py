"""The design file: YAML -> validated, immutable pydantic models.

Lengths are millimetres (``_mm``), angles degrees (``_deg``) in YAML; code that reads the spec
converts to radians where it computes. Every model forbids unknown keys, so a typo is an error
that names the field and the line, never a silently ignored value.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, PrivateAttr, ValidationError, ValidationInfo, field_validator, model_validator

from laminate.design.branches import Branch, outline_of_branches, source_loc
from laminate.design.errors import DesignError, LocatedProblems, Problem
from laminate.design.fields import NAME_PATTERN, Name, Point
from laminate.design.hardware import Hardware, hardware_problems
from laminate.design.identified import Identified
from laminate.design.outline_file import OutlineFile, outline_points
from laminate.design.port_spec import Ports
from laminate.design.problems import validation_problems
from laminate.design.stack import (
    BUILTIN_MATERIALS,
    MEASURED_WELD_WIDTH_MM,
    MIN_CHANNEL_WIDTH_MM,
    PLATE_THICKNESS_MM,
    PRESETS,
    RELEASE_CLEARANCE_MM,
    LaserSetting,
    Layer,
    Liner,
    Material,
    MaterialRules,
    Process,
    Strict,
)
from laminate.design.suggest import did_you_mean
from laminate.design.yamlio import FieldPath, format_loc, line_of, load_yaml

# Pinocchio names its world body "universe"; a link or joint called that would clash with it.
RESERVED_NAMES = frozenset({"universe"})
# 1/8 in (3.175 mm) dowel pins with a slip fit: 0.075 mm diametral clearance, to be tuned with
# the kerf of the cutter (kerf compensation makes the hole nominal).
PIN_DIAMETER_MM = 3.175
ALIGNMENT_HOLE_DIAMETER_MM = 3.25
# The fixture plate holds the pins in holes of the pin's own diameter: snug in acrylic or MDF, yet
# a pin pulls out by hand for the layer jobs (assumption; kerf compensation makes it nominal).
PIN_HOLE_DIAMETER_MM = PIN_DIAMETER_MM
# Drawn channel width: the narrowest open passage plus the widest weld measured (0.6 mm), so the
# passage stays at least MIN_CHANNEL_WIDTH_MM across the whole measured range of weld widths.
CHANNEL_WIDTH_MM = round(MIN_CHANNEL_WIDTH_MM + MEASURED_WELD_WIDTH_MM[1], 6)
# Second seal line of a double-sealed pouch, centre to centre from the first: one 0.5 mm weld
# plus 0.4 mm of clear film (the land's 0.3 mm and a third more). The first path runs half a weld
# outside the interior, so the second weld's outer edge is 1.4 mm out, inside the default 1.5 mm
# seal margin.
SEAL_LINE_SPACING_MM = 0.9
# FR4 cut past each side of a bridge by the release: the ends of a vector cut start and stop
# while the head accelerates, and the stack sits on the pins to within their 0.075 mm clearance.
BRIDGE_CUT_OVERLAP_MM = 0.5
# Clear film between each edge mouth's welds and the ends of the release film cut beside it: the
# clear film the design rules keep between any weld and the release melt (release_clearance).
MOUTH_CLEARANCE_MM = RELEASE_CLEARANCE_MM


class Pouch(Strict):
    """A rotary pouch: its inflating interior spans the gap, sealed all round by bond lines."""

    length_mm: float = Field(gt=0, le=500, description="interior length across the gap, mm")
    width_mm: float = Field(gt=0, le=500, description="interior width along the joint axis, mm")
    seal_margin_mm: float = Field(
        default=1.5, ge=0, le=50, description="bonded band around the interior, mm"
    )
    seal_lines: Literal[1, 2] = Field(
        default=1, description="weld lines sealing the pouch: 1, or 2 for a second line round the first"
    )
    seal_line_spacing_mm: float = Field(
        default=SEAL_LINE_SPACING_MM, gt=0, le=50,
        description="with seal_lines 2: centre to centre of the two seal welds, mm",
    )


class Sensor(Strict):
    """A liquid-metal (EGaIn) strain sensor package bonded across the gap beside the pouch."""

    length_mm: float = Field(default=10.0, gt=0, le=100, description="size across the gap, mm")
    width_mm: float = Field(default=10.0, gt=0, le=100, description="size along the joint axis, mm")
    # Thesis 1.2.1: two spin-coated Ecoflex 0030 layers (200 rpm) around an EGaIn trace, cut to
    # 1 cm x 1 cm; no thickness or mass is given. 1 mm and 1300 kg/m^3 (Ecoflex ~1070 plus the
    # EGaIn trace at 6250) are assumptions for the inertia only.
    thickness_mm: float = Field(default=1.0, gt=0, le=10, description="package thickness, mm")
    density_kg_m3: float = Field(default=1300.0, gt=0, description="package density, kg/m^3")
    spacing_mm: float = Field(default=1.0, ge=0, le=50, description="clear space between pouch seal and sensor pad, mm")
    faces: tuple[Literal["top", "bottom"], ...] = Field(
        default=("top", "bottom"), description="faces that carry a sensor (one per face)"
    )


JointModel = Literal["pin_hinge", "arc_flexure"]


class JointBase(Strict):
    """What every joint has, whichever way the linkage is described."""

    name: Name = Field(pattern=NAME_PATTERN, description="joint name, unique in the design")
    gap_mm: float = Field(gt=0, le=50, description="width of the gap between the links, mm")
    pouch: Pouch
    sensor: Sensor | None = Field(default=None, description="overrides the design's sensor")
    identified: Identified | None = None
    model: JointModel | None = Field(
        default=None, description="hinge kinematics for joint physics; default: the design's"
    )
    rated_pressure_kpa: float | None = Field(
        default=None, gt=0, le=1000, description="pressure the torque is rated at, kPa"
    )


class ChainJoint(JointBase):
    """A joint between two links of a chain, at the proximal end of the link that holds it."""

    axis_deg: float | None = Field(
        default=None,
        gt=0,
        lt=180,
        description=(
            "axis direction, degrees counter-clockwise from the incoming link's direction; "
            "default: perpendicular to the bisector of the incoming and outgoing links "
            "(90 when the heading does not change)"
        ),
    )


class AxisLine(Strict):
    """A joint axis line in the fabrication plane, through two points (mm)."""

    from_mm: Point
    to_mm: Point

    @model_validator(mode="after")
    def _distinct(self) -> AxisLine:
        if self.from_mm == self.to_mm:
            raise ValueError("from_mm and to_mm must differ")
        return self


class OutlineJoint(JointBase):
    """A joint given by an axis line that splits the outline."""

    axis: AxisLine


class ChainLink(Strict):
    """A straight rectangular link of a chain."""

    name: Name = Field(pattern=NAME_PATTERN)
    length_mm: float = Field(gt=0, le=2000, description="length along the chain centre line, mm")
    width_mm: float | None = Field(
        default=None, gt=0, le=2000, description="width, mm; default: the previous link's"
    )
    heading_deg: float = Field(
        default=0.0, gt=-90, lt=90, description="change of direction at this link's joint, degrees CCW"
    )


class BaseLink(Strict):
    name: Name = Field(default="base", pattern=NAME_PATTERN)
    length_mm: float = Field(gt=0, le=2000, description="length, mm")
    width_mm: float = Field(gt=0, le=2000, description="width, mm")


class ChainLinkWithJoint(ChainLink):
    joint: ChainJoint = Field(description="the joint at this link's proximal end")


class Chain(Strict):
    """A serial chain: the base link along +x from the origin, then links each behind a joint."""

    base: BaseLink
    links: tuple[ChainLinkWithJoint, ...] = Field(default=(), description="the main chain's links, each behind its joint")
    branches: tuple[Branch[ChainLinkWithJoint], ...] = Field(default=(), description="sub-chains leaving the sides of links")

    @model_validator(mode="after")
    def _has_a_joint(self) -> Chain:
        if not self.links and not self.branches:
            raise LocatedProblems([("a chain needs a joint: give links, branches or both", ("links",))])
        return self


class NamedPoint(Strict):
    name: Name = Field(pattern=NAME_PATTERN)
    at_mm: Point = Field(description="a point inside the link, mm")


class Outline(Strict):
    """An explicit outline polygon split into links by joint axis lines (as in popupCAD)."""

    points_mm: tuple[Point, ...] = Field(default=(), min_length=3, description="outline vertices, mm (or give file)")
    file: OutlineFile | None = Field(default=None, description="read points_mm from a layer of a DXF or SVG file")
    links: tuple[NamedPoint, ...] = Field(min_length=2, description="one named point in each link")
    base: Name = Field(description="name of the link fixed to the world")
    joints: tuple[OutlineJoint, ...] = Field(min_length=1)

    @model_validator(mode="after")
    def _points_or_file(self, info: ValidationInfo) -> Outline:
        """The points, or those read from ``file`` (relative to the folder in the validation context)."""
        points = outline_points(self.points_mm, self.file, Path((info.context or {}).get("folder", ".")))
        return self if points == self.points_mm else self.model_copy(update={"points_mm": points})


class Linkage(Strict):
    """Exactly one of ``chain`` or ``outline``."""

    chain: Chain | None = None
    outline: Outline | None = None
    # a chain with branches is laid out as its outline form: outline field -> the file's field
    _sources: dict[FieldPath, FieldPath] = PrivateAttr(default_factory=dict)

    @model_validator(mode="after")
    def _exactly_one(self) -> Linkage:
        if (self.chain is None) == (self.outline is None):
            raise ValueError("give exactly one of 'chain' or 'outline'")
        if self.chain is None or not self.chain.branches:
            return self
        outline, sources = outline_of_branches(self.chain.model_dump(mode="json", exclude_none=True))
        linkage = Linkage(outline=Outline.model_validate(outline))
        linkage._sources = sources
        return linkage


class FixturePlate(Strict):
    """The plate (``cut/fixture.dxf``) cut once on the laser bed and left there: its pin holes sit
    at the laser coordinates of every layer's alignment holes."""

    material: str = Field(default="acrylic", description="key into the material library (needs cut and mark settings)")
    thickness_mm: float = Field(default=PLATE_THICKNESS_MM, gt=0, le=30, description="plate thickness, mm")
    pin_hole_diameter_mm: float = Field(
        default=PIN_HOLE_DIAMETER_MM, gt=0, le=20, description="diameter of the holes the pins are pressed into, mm"
    )


class Release(Strict):
    """The release cut: the films along the part outline, and the whole stack across each bridge."""

    film: LaserSetting | None = Field(
        default=None, description="settings of the film cut along the outline; default: from the pouch cut_bond setting"
    )
    bridge: LaserSetting | None = Field(
        default=None, description="settings of the cut across each bridge; default: from the rigid layer's cut"
    )
    bridge_overlap_mm: float = Field(
        default=BRIDGE_CUT_OVERLAP_MM, ge=0, le=10, description="the bridge cut runs this far past each side of a bridge, mm"
    )
    mouth_clearance_mm: float = Field(
        default=MOUTH_CLEARANCE_MM, ge=0, le=10,
        description="edge mouths: the film cut stops this far (clear film, between the melt at its end and the mouth's outer "
                    "weld edge) short of each side of every mouth, whose film tab is then cut by hand, mm",
    )


class Fixtures(Strict):
    """Registration and release: alignment holes, the frame round the part, its bridges, the
    fixture plate and the release cut."""

    alignment_hole_diameter_mm: float = Field(
        default=ALIGNMENT_HOLE_DIAMETER_MM, gt=0, le=20, description="alignment hole diameter, mm (default: 1/8 in pins)"
    )
    frame_margin_mm: float = Field(
        default=10.0, gt=0, le=200, description="sheet border outside the part, holding the alignment holes, mm"
    )
    moat_mm: float = Field(
        default=2.0, gt=0, le=50, description="width of the clearance cut between part and frame in the rigid layer, mm"
    )
    bridge_width_mm: float = Field(
        default=1.0, gt=0, le=20, description="width of the tabs holding each link to the frame, mm"
    )
    bridges_per_link: int = Field(default=2, ge=2, le=8, description="tabs per link (at least two, so no link hangs on one)")
    plate: FixturePlate = Field(default_factory=FixturePlate, description="the plate that holds the pins on the laser bed")
    release: Release = Field(default_factory=Release, description="the release cut through the bonded stack")


class Channels(Strict):
    """Fluidic channels inside the pouch layers."""

    width_mm: float = Field(
        default=CHANNEL_WIDTH_MM, gt=0, le=20,
        description="channel width between its two weld centre lines, mm (the open passage is this less one weld width)",
    )
    min_bond_mm: float = Field(
        default=1.0, gt=0, le=20, description="between the weld centre lines of neighbouring channels, and to the part edge, mm"
    )


class EndEffector(Strict):
    link: Name = Field(pattern=NAME_PATTERN)
    at_mm: Point = Field(description="point in the fabrication plane, mm")


class MaterialPatch(Strict):
    """Fields of a material to override (or all of them, to add a new material)."""

    description: str | None = None
    density_kg_m3: float | None = Field(default=None, gt=0)
    kerf_mm: float | None = Field(default=None, ge=0, le=2)
    laser: dict[Process, LaserSetting] | None = None
    colour: str | None = Field(default=None, pattern=r"^#[0-9a-fA-F]{6}$")
    rules: MaterialRules | None = Field(default=None, description="design-rule limits to override")
    liner: Liner | None = Field(default=None, description="adhesive sheets: the release liner(s) it comes on")


class Stack(Strict):
    """A preset, or an explicit list of layers top to bottom."""

    preset: str | None = Field(default="thesis", description="name of a built-in stack")
    layers: tuple[Layer, ...] | None = Field(default=None, description="layers top to bottom")

    @model_validator(mode="after")
    def _one_source(self) -> Stack:
        if self.layers is not None and self.preset not in (None, "thesis"):
            raise ValueError("give either 'preset' or 'layers', not both")
        if self.layers is None and self.preset not in PRESETS:
            raise ValueError(f"unknown preset {self.preset!r}{did_you_mean(self.preset, PRESETS)}; "
                             f"known: {', '.join(PRESETS)}")
        return self

    def resolved(self) -> tuple[Layer, ...]:
        return self.layers if self.layers is not None else PRESETS[self.preset or "thesis"]


class Design(Strict):
    """A whole pouch-motor laminate linkage."""

    name: Name = Field(pattern=NAME_PATTERN, description="design name, used for the output folder")
    description: str = ""
    stack: Stack = Field(default_factory=Stack, description="'thesis' or {layers: [...]}")
    materials: dict[str, MaterialPatch] = Field(
        default_factory=dict, description="materials to add or override, merged over the built-ins"
    )
    linkage: Linkage
    sensor: Sensor = Field(default_factory=Sensor, description="default sensor of every joint")
    joint_model: JointModel = Field(default="pin_hinge", description="default hinge kinematics")
    rated_pressure_kpa: float = Field(
        # ~5 psi: the pump map (7) saturates near 2.4-4.8 psi at 12 V; 35 kPa is a typical
        # working pressure for TPU pouch motors (Niiyama 2015 ran up to ~40 kPa).
        default=35.0, gt=0, le=1000, description="default pressure torques are rated at, kPa"
    )
    fixtures: Fixtures = Field(default_factory=Fixtures)
    ports: Ports = Field(default_factory=Ports)
    channels: Channels = Field(default_factory=Channels)
    end_effector: EndEffector | None = Field(
        default=None, description="tool point; default: the far end of the last link"
    )
    hardware: Hardware | None = Field(
        default=None, description="the bench: Arduino, wiring and conditioning for laminate emulate, run and identify"
    )

    _lines: dict[FieldPath, int] = PrivateAttr(default_factory=dict)
    _file: str = PrivateAttr(default="<design>")
    _hash: str = PrivateAttr(default="")

    @field_validator("stack", mode="before")
    @classmethod
    def _stack_shorthand(cls, value: Any) -> Any:
        return {"preset": value} if isinstance(value, str) else value

    @model_validator(mode="after")
    def _cross_checks(self) -> Design:
        try:
            library = merge_materials(self.materials)
        except ValueError as err:  # an incomplete new material
            raise LocatedProblems([(str(err), ("materials",))]) from None
        layers = self.stack.resolved()
        stack_loc: FieldPath = ("stack", "layers") if self.stack.layers is not None else ("stack",)
        problems: list[tuple[str, FieldPath]] = []
        for index, layer in enumerate(layers):
            if layer.material not in library:
                problems.append((
                    f"layer {layer.name!r}: unknown material {layer.material!r}{did_you_mean(layer.material, library)}; "
                    f"known: {', '.join(sorted(library))}",
                    stack_loc + (index, "material") if self.stack.layers is not None else stack_loc,
                ))
        names = [layer.name for layer in layers]
        if len(set(names)) != len(names):
            problems.append(("stack: layer names must be unique", stack_loc))
        roles = [layer.role for layer in layers]
        if roles.count("rigid") != 1:
            problems.append(("stack: needs exactly one rigid layer", stack_loc))
        else:
            rigid = roles.index("rigid")
            if "pouch" not in roles[:rigid] or "pouch" not in roles[rigid + 1 :]:
                problems.append(("stack: needs a pouch layer on each side of the rigid layer", stack_loc))
        for kind, named in (("joint", self._joint_name_fields()), ("link", self._link_name_fields())):
            seen: set[str] = set()
            for name, loc in named:
                if name in seen:
                    problems.append((f"duplicate {kind} name {name!r}", loc))
                if name in RESERVED_NAMES:
                    problems.append((f"{kind} name {name!r} is reserved (the robot model's world frame); choose another", loc))
                seen.add(name)
        link_names = self.link_names
        outline = self.linkage.outline
        if outline is not None and outline.base not in link_names:
            problems.append((
                f"base link {outline.base!r} is not one of the links: {', '.join(link_names)}"
                f"{did_you_mean(outline.base, link_names)}",
                ("linkage", "outline", "base"),
            ))
        plate = self.fixtures.plate.material
        if plate not in library:
            problems.append((f"unknown plate material {plate!r}{did_you_mean(plate, library)}; "
                             f"known: {', '.join(sorted(library))}",
                             ("fixtures", "plate", "material")))
        else:
            missing = [p for p in ("cut", "mark") if p not in library[plate].laser]
            if missing:
                problems.append((
                    f"plate material {plate!r} needs laser settings for {' and '.join(missing)} "
                    "(pin holes are cut, the sheet outline scored)",
                    ("fixtures", "plate", "material"),
                ))
        if self.ports.link is not None and self.ports.link not in link_names:
            problems.append((f"ports.link {self.ports.link!r} is not one of the links: {', '.join(link_names)}"
                             f"{did_you_mean(self.ports.link, link_names)}",
                             ("ports", "link")))
        if self.end_effector is not None and self.end_effector.link not in link_names:
            problems.append((f"end_effector.link {self.end_effector.link!r} is not a link"
                             f"{did_you_mean(self.end_effector.link, link_names)}", ("end_effector", "link")))
        if self.hardware is not None:
            problems += hardware_problems(self.hardware, [name for name, _ in self._joint_name_fields()])
        if problems:
            raise LocatedProblems([(message, source_loc(self.linkage._sources, loc)) for message, loc in problems])
        return self

    def _joint_name_fields(self) -> list[tuple[str, FieldPath]]:
        if self.linkage.chain is not None:
            return [(link.joint.name, ("linkage", "chain", "links", i, "joint", "name"))
                    for i, link in enumerate(self.linkage.chain.links)]
        assert self.linkage.outline is not None
        return [(j.name, ("linkage", "outline", "joints", i, "name")) for i, j in enumerate(self.linkage.outline.joints)]

    def _link_name_fields(self) -> list[tuple[str, FieldPath]]:
        if self.linkage.chain is not None:
            chain = self.linkage.chain
            return [(chain.base.name, ("linkage", "chain", "base", "name"))] + [
                (link.name, ("linkage", "chain", "links", i, "name")) for i, link in enumerate(chain.links)
            ]
        assert self.linkage.outline is not None
        return [(link.name, ("linkage", "outline", "links", i, "name")) for i, link in enumerate(self.linkage.outline.links)]

    # --- derived views -------------------------------------------------------------------

    @property
    def joints(self) -> tuple[JointBase, ...]:
        """Every joint, in the order the file lists them."""
        if self.linkage.chain is not None:
            return tuple(link.joint for link in self.linkage.chain.links)
        assert self.linkage.outline is not None
        return self.linkage.outline.joints

    @property
    def link_names(self) -> list[str]:
        if self.linkage.chain is not None:
            chain = self.linkage.chain
            return [chain.base.name] + [link.name for link in chain.links]
        assert self.linkage.outline is not None
        return [link.name for link in self.linkage.outline.links]

    @property
    def base_link(self) -> str:
        if self.linkage.chain is not None:
            return self.linkage.chain.base.name
        assert self.linkage.outline is not None
        return self.linkage.outline.base

    @property
    def port_link(self) -> str:
        """The link every channel starts from: ``ports.link``, or the base."""
        return self.ports.link or self.base_link

    @property
    def layers(self) -> tuple[Layer, ...]:
        return self.stack.resolved()

    @property
    def material_library(self) -> dict[str, Material]:
        return merge_materials(self.materials)

    def material_of(self, layer: Layer) -> Material:
        return self.material_library[layer.material]

    def sensor_of(self, joint: JointBase) -> Sensor:
        return joint.sensor if joint.sensor is not None else self.sensor

    def joint_field(self, name: str) -> FieldPath:
        """The field path of joint ``name`` in the design file."""
        if self.linkage.chain is not None:
            for index, link in enumerate(self.linkage.chain.links):
                if link.joint.name == name:
                    return ("linkage", "chain", "links", index, "joint")
        else:
            assert self.linkage.outline is not None
            for index, joint in enumerate(self.linkage.outline.joints):
                if joint.name == name:
                    return source_loc(self.linkage._sources, ("linkage", "outline", "joints", index))
        raise KeyError(name)

    def problem(self, message: str, loc: FieldPath = ()) -> Problem:
        """A problem located at field path ``loc`` of this design's file."""
        loc = source_loc(self.linkage._sources, loc)
        return Problem(message, field=format_loc(loc), line=line_of(self._lines, loc) if loc else None)

    def error(self, message: str, loc: FieldPath = ()) -> DesignError:
        return DesignError(self.problem(message, loc), self._file)

    @property
    def source_file(self) -> str:
        return self._file

    @property
    def content_hash(self) -> str:
        """sha256 of the design's validated content (comments and key order do not matter)."""
        return self._hash


def merge_materials(patches: dict[str, MaterialPatch]) -> dict[str, Material]:
    """The built-in material library with the design's patches applied."""
    library = dict(BUILTIN_MATERIALS)
    for name, patch in patches.items():
        given = patch.model_dump(exclude_none=True)
        if name in library:
            base = library[name].model_dump()
            # a laser patch replaces only the processes it names
            given["laser"] = {**base["laser"], **given.get("laser", {})}
            # a rules patch replaces only the limits it names
            given["rules"] = {**base["rules"], **(patch.rules.model_dump(exclude_unset=True) if patch.rules else {})}
            library[name] = Material.model_validate({**base, **given})
        else:
            try:
                library[name] = Material(**given)
            except ValidationError as err:
                missing = ", ".join(str(e["loc"][0]) for e in err.errors())
                raise ValueError(f"new material {name!r} needs: {missing}") from None
    return library


def design_from_data(data: Any, file: str = "<design>", lines: dict[FieldPath, int] | None = None) -> Design:
    """Validate already-parsed YAML data. Raises :class:`DesignError` listing every problem."""
    lines = lines or {}
    if not isinstance(data, dict):
        raise DesignError(Problem("a design must be a mapping of keys to values", line=1), file)
    try:
        design = Design.model_validate(data, context={"folder": Path(file).parent})
    except ValidationError as err:
        raise DesignError(validation_problems(err, lines, Design), file) from None
    design._lines = lines
    design._file = file
    canonical = json.dumps(design.model_dump(mode="json"), sort_keys=True, separators=(",", ":"))
    design._hash = hashlib.sha256(canonical.encode()).hexdigest()
    return design


def load_design(path: str | Path) -> Design:
    """Read and validate a design file (safe YAML loader only)."""
    data, lines = load_yaml(Path(path))
    return design_from_data(data, str(path), lines)


def design_json_schema() -> dict[str, Any]:
    """The JSON Schema of the design file, for editors."""
    schema = Design.model_json_schema(mode="validation")
    # the validator also takes a preset name for the whole stack (``stack: thesis``)
    stack = schema["properties"]["stack"]
    stack["anyOf"] = [{"type": "string", "enum": sorted(PRESETS)}, {"$ref": stack.pop("$ref")}]
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "laminate design"
    return schema
