"""Inverse joint design: proposals analysed forward meet their targets; the CLI and its YAML."""

from __future__ import annotations

import copy
import math
from typing import Any

import pytest
import yaml
from typer.testing import CliRunner

from laminate.app.cli import app
from laminate.design.spec import ChainJoint, design_from_data
from laminate.design.stack import THESIS_LAYERS
from laminate.joint_physics import (
    MIN_POUCH_INTERIOR_MM,
    JointTargets,
    analyse_joint,
    pouch_offsets_m,
    pouch_torque_nm,
    propose_joint,
)

MM = 1e-3
KPA = 1e3
H = pouch_offsets_m(THESIS_LAYERS)

BASE: dict[str, Any] = {
    "name": "t",
    "linkage": {"chain": {"base": {"length_mm": 30, "width_mm": 20}, "links": [{"name": "l1", "length_mm": 40}]}},
}


def forward(joint_block: dict):
    """Put a proposed joint block into a design and analyse it as ``laminate check`` would."""
    data = copy.deepcopy(BASE)
    data["linkage"]["chain"]["links"][0]["joint"] = joint_block
    design = design_from_data(data)
    return analyse_joint(design, design.joints[0])


def targets(angle_deg, torque_nmm, width_mm, pressure_kpa=35.0, **kw) -> JointTargets:
    return JointTargets(math.radians(angle_deg), torque_nmm * MM, pressure_kpa * KPA, width_mm * MM, H, **kw)


def block_of(proposal, pressure_kpa) -> dict:
    return {
        "name": "j1", "gap_mm": round(proposal.gap_m / MM, 4), "model": proposal.targets.model,
        "rated_pressure_kpa": pressure_kpa,
        "pouch": {"length_mm": round(proposal.length_m / MM, 4), "width_mm": round(proposal.width_m / MM, 4),
                  "seal_margin_mm": round(proposal.targets.seal_margin_m / MM, 4)},
    }


CASES = [
    (60, 2.0, 12, {}),
    (90, 5.0, 15, {}),
    (45, 0.5, 6, {}),
    (80, 2.0, 12, {"model": "arc_flexure"}),
    (110, 5.0, 15, {"model": "arc_flexure"}),  # beyond any pin hinge: needs a wide arc gap
    (60, 2.0, 12, {"gap_m": 2.0 * MM}),
    (70, 3.0, 10, {"seal_margin_m": 1.0 * MM}),
]


@pytest.mark.parametrize("angle, torque, width, extra", CASES)
def test_proposal_analysed_forward_meets_the_targets(angle, torque, width, extra):
    t = targets(angle, torque, width, **extra)
    proposal = propose_joint(t)
    assert proposal.met, proposal.unmet
    analysis = forward(block_of(proposal, 35.0))
    for side in (analysis.top, analysis.bottom):
        assert side.limits.limit_rad >= math.radians(angle)
        assert side.blocked_torque_nm >= torque * MM
    assert analysis.lumped.theta_max_rad >= math.radians(angle) and analysis.lumped.theta_min_rad <= -math.radians(angle)
    assert proposal.width_m + 2 * t.seal_margin_m <= width * MM + 1e-12  # fits the room, seals included
    assert proposal.width_m >= MIN_POUCH_INTERIOR_MM * MM - 1e-12
    if "gap_m" in extra:
        assert proposal.gap_m == extra["gap_m"]


@pytest.mark.parametrize("angle, torque, width, extra", CASES[:4])
def test_proposal_is_not_oversized(angle, torque, width, extra):
    t = targets(angle, torque, width, **extra)
    p = propose_joint(t)
    smaller = dict(block_of(p, 35.0))
    smaller["pouch"] = dict(smaller["pouch"], length_mm=round(p.length_m / MM - 0.3, 4),
                            width_mm=round(max(p.width_m / MM - 0.3, 1.0), 4))
    analysis = forward(smaller)
    meets = (analysis.top.limits.limit_rad >= math.radians(angle)
             and analysis.top.blocked_torque_nm >= torque * MM)
    assert not meets  # a pouch 0.3 mm smaller each way misses a target: the search found the edge


def test_torque_at_an_angle_round_trip():
    t = targets(90, 2.0, 12, torque_angle_rad=math.radians(85))
    p = propose_joint(t)
    assert p.met
    for pouch in p.pouches():
        assert pouch_torque_nm(pouch, t.pressure_pa, math.radians(85)) >= 2.0 * MM


def test_unreachable_angle_gives_best_attempt_that_meets_the_rest():
    p = propose_joint(targets(110, 5.0, 15))  # pin hinge: stroke below 100.9 deg however long
    assert p.unmet == ("angle",)
    assert math.radians(95) < p.reach_rad <= p.best_reach_rad < 2 * math.acos(2 / math.pi)
    assert p.torque_nm >= 5.0 * MM
    assert p.length_m <= t_default_max_length() + 1e-12


def t_default_max_length() -> float:
    return targets(60, 1, 12).max_length_m


def test_unreachable_torque_gives_best_attempt_that_meets_the_rest():
    p = propose_joint(targets(60, 200.0, 12))
    assert p.unmet == ("torque",)
    assert p.reach_rad >= math.radians(60)
    assert p.torque_nm == pytest.approx(p.best_torque_nm, rel=1e-3)
    assert p.torque_nm < 200.0 * MM


def test_bad_targets_are_rejected():
    with pytest.raises(ValueError, match="seal margins"):
        propose_joint(targets(60, 2.0, 4.0))
    with pytest.raises(ValueError, match="angle range"):
        propose_joint(targets(0, 2.0, 12))


# --- command line ------------------------------------------------------------------------------

runner = CliRunner()


def run(*args: str):
    return runner.invoke(app, ["design-joint", *args])


def test_cli_yaml_validates_as_chain_joint_and_meets_targets():
    result = run("--angle-range", "75", "--torque", "3", "--pressure", "30", "--max-width", "12",
                 "--name", "elbow", "--yaml")
    assert result.exit_code == 0, result.output
    block = yaml.safe_load(result.stdout)
    joint = ChainJoint.model_validate(block)
    assert joint.name == "elbow" and joint.rated_pressure_kpa == 30
    analysis = forward(block)
    assert analysis.top.limits.limit_rad >= math.radians(75)
    assert analysis.top.blocked_torque_nm >= 3 * MM  # at the joint's rated pressure, 30 kPa
    assert joint.pouch.width_mm + 2 * joint.pouch.seal_margin_mm <= 12


def test_cli_cannot_meet_exits_1_and_names_the_target():
    result = run("--angle-range", "120", "--torque", "2", "--pressure", "35", "--max-width", "12", "--yaml")
    assert result.exit_code == 1
    assert "cannot meet the angle range" in result.stderr
    assert "cannot meet the torque" not in result.stderr
    block = yaml.safe_load(result.stdout)  # the best attempt is still a valid joint
    ChainJoint.model_validate(block)
    assert "NOT MET: angle" in result.stdout


def test_cli_arc_model_reaches_beyond_the_pin_limit():
    result = run("--angle-range", "120", "--torque", "2", "--pressure", "35", "--max-width", "12",
                 "--model", "arc_flexure", "--yaml")
    assert result.exit_code == 0, result.output
    analysis = forward(yaml.safe_load(result.stdout))
    assert analysis.geometry.model == "arc_flexure"
    assert analysis.top.limits.limit_rad >= math.radians(120)


def test_cli_bad_input_exits_2():
    result = run("--angle-range", "60", "--torque", "2", "--pressure", "35", "--max-width", "3")
    assert result.exit_code == 2
    assert "seal margins" in result.stderr


def test_cli_gap_collision_names_the_gap_and_warns_below_the_minimum():
    result = run("--angle-range", "60", "--torque", "5", "--pressure", "35", "--max-width", "20", "--gap", "0.1")
    assert result.exit_code == 1
    err = " ".join(result.stderr.split())  # rich wraps lines
    assert "±12.9° (collision / collision)" in result.stdout  # the proposal's table: the report
    assert "the given --gap 0.1 mm collides at ±12.9 deg" in err and "widen --gap" in err
    assert "however long" not in err  # the stroke is not what binds
    assert "warning: --gap 0.1 mm is below the 0.5 mm" in err
    wide = run("--angle-range", "60", "--torque", "5", "--pressure", "35", "--max-width", "20", "--gap", "1.0")
    assert wide.exit_code == 0 and "warning" not in wide.stderr


def test_pin_hinge_ceiling_is_computed_from_the_pouch_model():
    from laminate.app.cli.joint_proposal import pin_hinge_stroke_ceiling_rad

    assert pin_hinge_stroke_ceiling_rad() == pytest.approx(2 * math.acos(2 / math.pi), abs=1e-9)
    result = run("--angle-range", "110", "--torque", "5", "--pressure", "35", "--max-width", "15")
    assert result.exit_code == 1
    err = " ".join(result.stderr.split())
    assert f"stroke stays below {math.degrees(pin_hinge_stroke_ceiling_rad()):.1f} deg however long" in err
    # a short pouch, not the pin hinge, is what limits a reachable angle
    short = run("--angle-range", "95", "--torque", "2", "--pressure", "35", "--max-width", "15", "--max-length", "8")
    assert short.exit_code == 1
    assert "--max-length 8 mm" in " ".join(short.stderr.split())
