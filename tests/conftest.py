"""Shared fixtures: the shipped designs, generated chains, two outline-form designs, and builds.

Laminates and builds are made once per session and shared, so the suite stays fast; tests only
read them.
"""

from __future__ import annotations

import copy
import functools
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from design_examples import chain_design
from laminate.app.cli import app
from laminate.design.spec import Design, design_from_data, load_design
from laminate.layout.build import build_laminate
from laminate.layout.layers.paths import Laminate

REPO = Path(__file__).resolve().parents[1]
DESIGNS = REPO / "designs"
SHIPPED = ("single_joint", "manipulator_3dof")
# The gallery (README "Gallery"): checked, built and simulated in tests/test_gallery.py.
GALLERY = ("gripper_2finger", "arm_4dof_oblique", "tree_3arms", "paddle_2dof_dxf")
CHAIN_SIZES = (1, 3, 8)


def outline_joint(name: str, start: tuple[float, float], end: tuple[float, float], gap_mm: float = 1.0) -> dict[str, Any]:
    return {
        "name": name,
        "gap_mm": gap_mm,
        "pouch": {"length_mm": 8, "width_mm": 9},
        "axis": {"from_mm": list(start), "to_mm": list(end)},
    }


# A 90 x 36 mm rectangle split by one oblique axis through (38, 0) and (52, 36). The axis points
# are given inside the outline, a quarter and three quarters along that chord, so the axis line
# must be extended to the outline to find the chord.
OBLIQUE_RECT_MM = (90.0, 36.0)
OBLIQUE_CHORD_MM = ((38.0, 0.0), (52.0, 36.0))
OBLIQUE_GAP_MM = 1.2
OBLIQUE_OUTLINE: dict[str, Any] = {
    "name": "outline_oblique",
    "linkage": {
        "outline": {
            "points_mm": [[0, 0], [90, 0], [90, 36], [0, 36]],
            "links": [{"name": "base", "at_mm": [10, 18]}, {"name": "arm", "at_mm": [80, 18]}],
            "base": "base",
            "joints": [outline_joint("hinge", (41.5, 9.0), (48.5, 27.0), OBLIQUE_GAP_MM)],
        }
    },
}

# A 150 x 40 mm strip cut in three by two axes across it at x = 40 and x = 110; the joints are
# listed right first, and the base is the middle link, so the tree must come from adjacency.
THREE_RECT_MM = (150.0, 40.0)
THREE_AXES_X_MM = {"jl": 40.0, "jr": 110.0}
THREE_LINK_OUTLINE: dict[str, Any] = {
    "name": "outline_three",
    "linkage": {
        "outline": {
            "points_mm": [[0, 0], [150, 0], [150, 40], [0, 40]],
            "links": [
                {"name": "left", "at_mm": [10, 20]},
                {"name": "mid", "at_mm": [75, 20]},
                {"name": "right", "at_mm": [140, 20]},
            ],
            "base": "mid",
            "joints": [outline_joint("jr", (110, 40), (110, 0)), outline_joint("jl", (40, 0), (40, 40))],
        }
    },
}

GEOMETRY_KEYS = (*SHIPPED, *(f"chain_{n}" for n in CHAIN_SIZES), "outline_oblique", "outline_three")


@functools.cache
def design_for(key: str) -> Design:
    """The design called ``key``: a shipped file, ``chain_<n>``, or an outline-form design."""
    if key in SHIPPED:
        return load_design(DESIGNS / f"{key}.yaml")
    if key.startswith("chain_"):
        return chain_design(int(key.removeprefix("chain_")))
    data = {"outline_oblique": OBLIQUE_OUTLINE, "outline_three": THREE_LINK_OUTLINE}[key]
    return design_from_data(copy.deepcopy(data), f"<{key}>")


@functools.cache
def laminate_for(key: str) -> Laminate:
    return build_laminate(design_for(key))


@pytest.fixture(scope="session")
def outline_data() -> Callable[[str], dict[str, Any]]:
    """A fresh copy of an outline-form design's data: ``oblique`` or ``three``."""
    sources = {"oblique": OBLIQUE_OUTLINE, "three": THREE_LINK_OUTLINE}
    return lambda which: copy.deepcopy(sources[which])


@pytest.fixture(scope="session")
def shipped_builds(tmp_path_factory) -> dict[str, Path]:
    """The shipped designs, each built once with ``laminate build`` into its own folder."""
    root = tmp_path_factory.mktemp("built")
    runner = CliRunner()
    out = {}
    for name in SHIPPED:
        target = root / name
        result = runner.invoke(app, ["build", str(DESIGNS / f"{name}.yaml"), "-o", str(target)])
        assert result.exit_code == 0, result.output
        out[name] = target
    return out
