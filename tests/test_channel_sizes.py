"""The router keeps its own rules: for every channel width and bond the schema accepts, either
the laid channels pass the films' weld-aware rules, or the size is refused before anything is
routed, naming the field and the least value that works."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from design_examples import chain_data
from laminate.app.cli import app
from laminate.design.errors import DesignError
from laminate.design.release_settings import release_weld_width_mm
from laminate.design.spec import Design, design_from_data
from laminate.layout.build import build_laminate
from laminate.rules import run_rules

WELD_RULES = ("min_channel_width", "channel_clearance", "release_clearance", "min_bond")
SIZES_MM = st.integers(20, 250).map(lambda hundredths: hundredths / 100.0)


def _design(width_mm: float, bond_mm: float) -> Design:
    """A two-joint chain roomy enough for channels up to 2.5 mm wide and 2.5 mm apart."""
    data = chain_data(2)
    base = data["linkage"]["chain"]["base"]
    base.update(length_mm=80.0, width_mm=60.0)
    for link in data["linkage"]["chain"]["links"]:
        link["length_mm"] = 60.0
    data["channels"] = {"width_mm": width_mm, "min_bond_mm": bond_mm}
    return design_from_data(data, "<channels>")


def _least(design: Design) -> dict[str, float]:
    """What the films' rules need of each field, from the film's own limits and welds, mm."""
    tpu = design.material_library["tpu"]
    weld, window = tpu.weld_width_mm("bond"), tpu.weld_width_mm("cut_bond")
    melt = release_weld_width_mm(design)
    return {
        "width_mm": tpu.rules.min_channel_width_mm + weld,
        "min_bond_mm": max(tpu.rules.min_bond_land_mm + (weld + max(weld, window)) / 2.0,
                           tpu.rules.release_clearance_mm + (weld + melt) / 2.0),
    }


def _laid_or_refused(width_mm: float, bond_mm: float) -> None:
    design = _design(width_mm, bond_mm)
    least = _least(design)
    short = [key for key, value in (("width_mm", width_mm), ("min_bond_mm", bond_mm)) if value < least[key] - 1e-9]
    if short:
        with pytest.raises(DesignError) as err:
            build_laminate(design)
        (problem,) = err.value.problems
        assert problem.field in [f"channels.{key}" for key in short], problem
        key = problem.field.split(".")[1]
        assert f"at least {math.ceil(least[key] * 100 - 1e-9) / 100:.2f} mm" in problem.message, problem.message
        return
    results = {r.rule: r for r in run_rules(build_laminate(design))}
    for rule in WELD_RULES:
        assert results[rule].status != "fail", (width_mm, bond_mm, results[rule].where)


@settings(max_examples=30, derandomize=True, deadline=None, database=None)
@given(width_mm=SIZES_MM, bond_mm=SIZES_MM)
def test_every_accepted_channel_size_is_laid_within_the_films_rules(width_mm, bond_mm):
    _laid_or_refused(width_mm, bond_mm)


@pytest.mark.parametrize(("width_mm", "bond_mm"), [(1.3, 0.8), (0.99, 1.0), (1.0, 0.89), (1.0, 0.9), (1.1, 1.0)])
def test_sizes_at_and_just_under_the_limits(width_mm, bond_mm):
    """The issue's chain (1.3 mm channels, 0.8 mm bonds: 0.3 mm of film to the release melt where
    0.4 is needed) is refused; the least sizes that work are laid and pass."""
    _laid_or_refused(width_mm, bond_mm)


def test_the_refusal_is_one_line_naming_file_field_and_line(tmp_path):
    import yaml

    data = chain_data(1)
    data["channels"] = {"width_mm": 1.3, "min_bond_mm": 0.8}
    path = tmp_path / "tight.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    result = CliRunner().invoke(app, ["check", str(path)])
    assert result.exit_code == 2
    line = next(n for n, text in enumerate(path.read_text().splitlines(), start=1) if "min_bond_mm" in text)
    (message,) = [m for m in result.output.splitlines() if m.startswith("error:")]
    assert f"tight.yaml:{line}: channels.min_bond_mm: 0.8 mm is less than the 0.90 mm" in message
    assert "release_clearance_mm is 0.4 mm" in message and "Traceback" not in result.output
