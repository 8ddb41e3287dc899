"""The words of a shipped design agree with its numbers: its ``description`` (which the
fabrication sheet copies) names each joint's axis and turn as the YAML gives them."""

from __future__ import annotations

import re
from typing import Any

import pytest
import yaml

from conftest import DESIGNS, SHIPPED


def joint_clauses(description: str) -> dict[int, str]:
    """``joint 2 oblique with its axis at 55 degrees ...`` -> {2: "oblique with its axis ..."}."""
    parts = re.split(r"\bjoint (\d+)\b", " ".join(description.split()))
    return {int(number): text for number, text in zip(parts[1::2], parts[2::2], strict=True)}


def description_problems(data: dict[str, Any]) -> list[str]:
    """Where a chain design's description disagrees with its joints (empty: it agrees)."""
    description = data.get("description", "")
    links = data["linkage"]["chain"]["links"]
    problems = []
    dof = re.search(r"\b(\d+)-DOF\b", description)
    if dof and int(dof.group(1)) != len(links):
        problems.append(f"'{dof.group(0)}' but {len(links)} joints")
    for number, clause in joint_clauses(description).items():
        if not 1 <= number <= len(links):
            problems.append(f"joint {number} is described but there are {len(links)} joints")
            continue
        link = links[number - 1]
        axis, turn = link["joint"].get("axis_deg"), link.get("heading_deg")
        for degrees in re.findall(r"(\d+(?:\.\d+)?) degrees?", clause):
            if float(degrees) not in (axis, turn):
                problems.append(f"joint {number} is described with {degrees} degrees, but its axis_deg is {axis} "
                                f"and its link's heading_deg {turn}")
        if "across the chain" in clause and axis is not None:
            problems.append(f"joint {number} is 'across the chain' but has axis_deg {axis}")
        if "oblique" in clause and axis is None:
            problems.append(f"joint {number} is 'oblique' but has no axis_deg")
        if "turn" in clause and not turn:
            problems.append(f"joint {number} follows a 'turn' but its link has no heading_deg")
    return problems


def shipped(name: str) -> dict[str, Any]:
    return yaml.safe_load((DESIGNS / f"{name}.yaml").read_text(encoding="utf-8"))


@pytest.mark.parametrize("name", SHIPPED)
def test_the_description_matches_the_design(name):
    assert description_problems(shipped(name)) == []


@pytest.mark.parametrize("description, says", [
    ("3-DOF arm: joint 1 across the chain, joint 2 oblique at 45 degrees, joint 3 across the chain after a "
     "30 degree turn.", "joint 2 is described with 45 degrees, but its axis_deg is 55"),
    ("2-DOF arm", "'2-DOF' but 3 joints"),
    ("joint 1 oblique", "joint 1 is 'oblique' but has no axis_deg"),
    ("joint 2 across the chain", "joint 2 is 'across the chain' but has axis_deg 55"),
    ("joint 4 at the tip", "joint 4 is described but there are 3 joints"),
])
def test_drift_is_caught(description, says):
    data = shipped("manipulator_3dof")
    data["description"] = description
    assert says in " | ".join(description_problems(data))
