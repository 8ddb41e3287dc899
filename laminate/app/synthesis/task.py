"""The task file of ``laminate synthesize``: what the robot must do, validated like a design.

YAML -> :class:`Task` (pydantic, unknown keys refused), every problem a
:class:`~laminate.design.errors.DesignError` naming the file, the field and the YAML line. Lengths mm,
angles degrees, masses grams, as in a design; the stack, materials, channels and ports sections
are the design file's own models, copied into every design the search makes.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

from pydantic import Field, ValidationError, field_validator, model_validator

from laminate.design.errors import DesignError, LocatedProblems, Problem
from laminate.design.fields import NAME_PATTERN, Name
from laminate.design.port_spec import Ports
from laminate.design.problems import validation_problems
from laminate.design.spec import Channels, MaterialPatch, Stack
from laminate.design.stack import Strict
from laminate.design.yamlio import load_yaml

Family = Literal["chain", "gripper", "template"]
Objective = Literal["tracking_mm", "torque_margin", "area_mm2", "joints", "aperture_mm", "grip_force_n"]
Point3 = tuple[float, float, float]

MAX_JOINTS = 8
"""Most joints a chain (or a finger) of the search may have: each pair of pouches needs two ports
on the base, and eight joints is already sixteen tubes."""
GRIPPER_OBJECTIVES = frozenset({"aperture_mm", "grip_force_n"})


class Circle(Strict):
    """A tip circle to track: radius mm, frequency Hz."""

    radius_mm: float = Field(gt=0, le=100, description="circle radius, mm")
    freq_hz: float = Field(gt=0, le=5, description="laps per second, Hz")


class TipPath(Strict):
    circle: Circle


class Targets(Strict):
    points_mm: tuple[Point3, ...] = Field(min_length=1, description="tip positions to reach and hold, mm, fabrication frame")
    tolerance_mm: float = Field(default=1.0, gt=0, le=20, description="how far the tip may miss a point, mm")
    path: TipPath | None = Field(default=None, description="a path to track after the points")


class Task(Strict):
    """One ``laminate synthesize`` task (see the README's synthesize section)."""

    name: Name = Field(pattern=NAME_PATTERN, description="task name: the study's and the designs' names start with it")
    family: Family = Field(description="chain: a serial chain; gripper: fingers on a palm; template: a design's numbers")
    joints: int | tuple[int, int] | None = Field(default=None, description="joint count or [min, max] (per finger)")
    fingers: int | None = Field(default=None, ge=2, le=2, description="gripper only: fingers on the palm")
    sheet_mm: tuple[float, float] = Field(description="the sheet the laminate (with its frame) must fit, mm")
    stack: Stack = Field(default_factory=Stack, description="as in a design: 'thesis' or {layers: [...]}")
    materials: dict[str, MaterialPatch] = Field(default_factory=dict, description="as in a design")
    channels: Channels | None = Field(default=None, description="as in a design")
    ports: Ports | None = Field(default=None, description="as in a design")
    gravity_direction: Point3 = Field(default=(0.0, 0.0, -1.0), description="gravity in the fabrication frame (any length)")
    payload_g: float = Field(default=0.0, ge=0, le=1000, description="mass held at the tip (each fingertip), g")
    targets: Targets
    objectives: tuple[Objective, ...] = Field(min_length=1, description="what the search optimises")
    template: Path | None = Field(default=None, description="template family: the design whose numbers vary")
    vary: dict[str, tuple[float, float]] = Field(default_factory=dict,
                                                 description="template family: field path -> [low, high]")

    @field_validator("stack", mode="before")
    @classmethod
    def _stack_shorthand(cls, value: Any) -> Any:
        return {"preset": value} if isinstance(value, str) else value

    @model_validator(mode="after")
    def _cross_checks(self) -> Task:
        problems = self._family_problems() + self._number_problems()
        if problems:
            raise LocatedProblems(problems)
        return self

    def _family_problems(self) -> list[tuple[str, tuple[str | int, ...]]]:
        out: list[tuple[str, tuple[str | int, ...]]] = []
        if self.family in ("chain", "gripper") and self.joints is None:
            out.append((f"the {self.family} family needs a joint count or a [min, max] range", ("joints",)))
        if self.family == "gripper" and self.fingers is None:
            out.append(("the gripper family needs the number of fingers", ("fingers",)))
        if self.family != "gripper" and self.fingers is not None:
            out.append(("only a gripper has fingers", ("fingers",)))
        if self.family == "template" and (self.template is None or not self.vary):
            out.append(("the template family needs a template design and the fields to vary", ("template",)))
        if self.family != "template" and (self.template is not None or self.vary):
            out.append(("only the template family has a template and fields to vary", ("template",)))
        for i, name in enumerate(self.objectives):
            if name in GRIPPER_OBJECTIVES and self.family != "gripper":
                out.append((f"{name} measures a gripper; this is a {self.family} task", ("objectives", i)))
            if name in self.objectives[:i]:
                out.append((f"{name} is listed twice", ("objectives", i)))
        return out

    def _number_problems(self) -> list[tuple[str, tuple[str | int, ...]]]:
        out: list[tuple[str, tuple[str | int, ...]]] = []
        lo, hi = self.joint_range
        if not 1 <= lo <= hi <= MAX_JOINTS:
            out.append((f"joints must be 1 to {MAX_JOINTS}, the range low to high, got {self.joints}", ("joints",)))
        if min(self.sheet_mm) <= 0:
            out.append(("the sheet's sides must be positive, mm", ("sheet_mm",)))
        if not any(self.gravity_direction):
            out.append(("gravity's direction must be a non-zero vector", ("gravity_direction",)))
        for path, (low, high) in self.vary.items():
            if not low < high:
                out.append((f"the range must be [low, high] with low < high, got [{low:g}, {high:g}]", ("vary", path)))
        return out

    @property
    def joint_range(self) -> tuple[int, int]:
        """(fewest, most) joints of a chain or a finger; (1, 1) when the family does not count them."""
        if self.joints is None:
            return (1, 1)
        return (self.joints, self.joints) if isinstance(self.joints, int) else self.joints

    @property
    def payload_kg(self) -> float:
        return self.payload_g * 1e-3


def task_from_data(data: Any, file: str, lines: dict[Any, int] | None = None) -> Task:
    """Validate parsed YAML; raises :class:`DesignError` listing every problem with its line."""
    lines = lines or {}
    if not isinstance(data, dict):
        raise DesignError(Problem("a task must be a mapping of keys to values", line=1), file)
    try:
        task = Task.model_validate(data)
    except ValidationError as err:
        raise DesignError(validation_problems(err, lines), file) from None
    if task.template is not None and not task.template.is_absolute():
        task = task.model_copy(update={"template": Path(file).parent / task.template})
    return task


def load_task(path: Path) -> Task:
    """Read and validate a task file (the template design, if any, is read by the search)."""
    data, lines = load_yaml(path)
    return task_from_data(data, str(path), lines)
