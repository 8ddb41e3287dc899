"""Designs from sampled numbers: each family asks a sampler for its numbers and returns the
design file's data (plain YAML data, the same mapping ``designs/NN_<name>.yaml`` is written from).

The sampler is Optuna's trial (``suggest_int``, ``suggest_float``); the numbers are drawn on the
grid a laser and a lab can hold (:data:`STEP_MM` for lengths, :data:`STEP_DEG` for angles), so the
design file written carries exactly the numbers the trial was scored on.

- ``chain``: a serial chain along +x from its base. Per joint it draws the link's length, the
  change of heading and the joint axis, and the pouch's length and width; the base and the
  links' common width are drawn once.
- ``template``: a design file whose fields named in the task's ``vary`` are drawn in their ranges.
"""

from __future__ import annotations

import copy
import re
from typing import Any, Protocol

from laminate.app.synthesis.task import Task
from laminate.design.errors import DesignError, Problem
from laminate.design.yamlio import load_yaml

STEP_MM = 0.5
"""Grid of every drawn length, mm: finer than a link's tolerance on a hand-laid stack."""
STEP_DEG = 5.0
"""Grid of every drawn angle, degrees."""
TEMPLATE_STEP = 0.1
"""Grid of a template's varied numbers (mm or degrees, whatever the field's unit)."""
# Ranges of the chain family, mm and degrees, about manipulator_3dof's (base 36 x 34, links 34-40
# long, 34 wide, 8 x 9 mm pouches): a joint's chord holds the pouch, its seals, the sensor and the
# channels passing it (~23 mm for a 9 mm pouch), and the base the ports.
BASE_LENGTH_MM = (30.0, 46.0)
BASE_WIDTH_MM = (34.0, 50.0)
LINK_WIDTH_MM = (30.0, 44.0)
LINK_LENGTH_MM = (24.0, 50.0)
HEADING_DEG = (-20.0, 20.0)
AXIS_DEG = (45.0, 135.0)
"""axis_deg of the design file: 90 is across the chain"""
POUCH_LENGTH_MM = (6.0, 11.0)
POUCH_WIDTH_MM = (6.0, 11.0)
GAP_MM = 1.0
"""the thesis's joint gap (manipulator_3dof), mm"""


class Sampler(Protocol):
    """What a family asks of Optuna's trial."""

    def suggest_int(self, name: str, low: int, high: int) -> int: ...

    def suggest_float(self, name: str, low: float, high: float, *, step: float | None = None) -> float: ...


def _mm(s: Sampler, name: str, span: tuple[float, float], step: float = STEP_MM) -> float:
    return round(s.suggest_float(name, span[0], span[1], step=step), 6)


def shared_sections(task: Task) -> dict[str, Any]:
    """The task's stack, materials, channels and ports, as a design file gives them."""
    stack = task.stack.model_dump(mode="json", exclude_defaults=True)
    out: dict[str, Any] = {"stack": "thesis" if stack in ({}, {"preset": "thesis"}) else stack}
    if task.materials:
        out["materials"] = {k: v.model_dump(mode="json", exclude_defaults=True) for k, v in task.materials.items()}
    for key in ("channels", "ports"):
        section = getattr(task, key)
        if section is not None:
            out[key] = section.model_dump(mode="json", exclude_defaults=True)
    return out


def chain_design(task: Task, s: Sampler, name: str) -> dict[str, Any]:
    """A serial chain drawn by ``s`` (see the module docstring)."""
    lo, hi = task.joint_range
    n = s.suggest_int("joints", lo, hi) if hi > lo else lo
    width = _mm(s, "link_width_mm", LINK_WIDTH_MM)
    links = []
    for i in range(1, n + 1):
        joint = {"name": f"j{i}", "gap_mm": GAP_MM,
                 "axis_deg": _mm(s, f"j{i}_axis_deg", AXIS_DEG, STEP_DEG),
                 "pouch": {"length_mm": _mm(s, f"j{i}_pouch_length_mm", POUCH_LENGTH_MM),
                           "width_mm": _mm(s, f"j{i}_pouch_width_mm", POUCH_WIDTH_MM)}}
        link: dict[str, Any] = {"name": f"link{i}", "length_mm": _mm(s, f"link{i}_length_mm", LINK_LENGTH_MM)}
        if i == 1:
            link["width_mm"] = width
        else:
            link["heading_deg"] = _mm(s, f"link{i}_heading_deg", HEADING_DEG, STEP_DEG)
        links.append({**link, "joint": joint})
    base = {"name": "base", "length_mm": _mm(s, "base_length_mm", BASE_LENGTH_MM),
            "width_mm": _mm(s, "base_width_mm", BASE_WIDTH_MM)}
    return {"name": name, "description": f"laminate synthesize: task {task.name}, {n}-joint chain",
            **shared_sections(task), "linkage": {"chain": {"base": base, "links": links}}}


_PART = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


def field_path(text: str) -> tuple[str | int, ...]:
    """``linkage.chain.links[0].length_mm`` -> ``('linkage', 'chain', 'links', 0, 'length_mm')``."""
    return tuple(int(index) if index else key for key, index in _PART.findall(text))


def _parent(data: Any, path: tuple[str | int, ...]) -> Any:
    for key in path[:-1]:
        data = data[key]
    return data


def load_template(task: Task, task_file: str) -> dict[str, Any]:
    """The template design's data, every ``vary`` path checked to name a number in it."""
    assert task.template is not None, "Task refuses a template family without a template"
    data, _ = load_yaml(task.template)
    for text in task.vary:
        path = field_path(text)
        try:
            value = _parent(data, path)[path[-1]]
        except (KeyError, IndexError, TypeError):
            value = None
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise DesignError(Problem(f"{text!r} names no number in the template {task.template}",
                                      field=f"vary.{text}"), task_file)
    return data


def template_design(task: Task, template: dict[str, Any], s: Sampler, name: str) -> dict[str, Any]:
    """The template with every ``vary`` field drawn in its range (on :data:`TEMPLATE_STEP`)."""
    data = copy.deepcopy(template)
    for text, span in task.vary.items():
        path = field_path(text)
        _parent(data, path)[path[-1]] = _mm(s, text, span, TEMPLATE_STEP)
    data["name"] = name
    return data
