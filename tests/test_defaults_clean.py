"""Defaults that pass clean: the tool's own default sizes stand at least 10 % (the rules' warning
band) inside every rule's limit, so a design that sets no value near a limit never warns, and
``laminate check`` prints no warning on either shipped design."""

from __future__ import annotations

import json

import pytest
import yaml
from typer.testing import CliRunner

from conftest import DESIGNS, SHIPPED
from design_examples import chain_data, tree_data
from laminate.app.cli import app
from laminate.design.spec import Ports, design_from_data
from laminate.layout.build import build_laminate
from laminate.rules import WARN_FRACTION, run_rules

# A count, not a size: each link has exactly the bridges it asks for (fixtures.bridges_per_link).
COUNT_RULES = {"bridges"}


@pytest.mark.parametrize("key", SHIPPED)
def test_laminate_check_warns_of_nothing_on_the_shipped_designs(key):
    result = CliRunner().invoke(app, ["check", str(DESIGNS / f"{key}.yaml"), "--json"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert [(r["rule"], r["value"], r["limit"]) for r in report["rules"] if r["status"] != "pass"] == []


def _defaults(which: str, style: str) -> dict:
    data = {
        **{key: yaml.safe_load((DESIGNS / f"{key}.yaml").read_text()) for key in SHIPPED},
        "chain_3": chain_data(3),
        "tree": tree_data((1, 2)),
    }[which]
    data["ports"] = {"style": style}
    return data


@pytest.mark.parametrize("style", ["edge", "barb"])
@pytest.mark.parametrize("which", [*SHIPPED, "chain_3", "tree"])
def test_every_rule_has_its_margin_on_designs_that_set_no_size(which, style):
    """Every size rule's value is at least 10 % beyond its limit (a limit of 0 or a most: within
    it) on designs whose ports, channels, seals and materials are the defaults."""
    results = run_rules(build_laminate(design_from_data(_defaults(which, style))))
    for r in results:
        assert r.status == "pass", (r.rule, r.value, r.limit, r.where)
        if r.value is None or r.limit is None or r.rule in COUNT_RULES or r.limit == 0:
            continue
        assert r.value >= r.limit * (1.0 + WARN_FRACTION), (r.rule, r.value, r.limit, r.where)


def test_the_default_port_sizes_stand_clear_of_their_rules():
    """The sizes the ports section derives (a mouth's open width, the spacing the default pitch
    gives top and bottom mouths) against what mouth_width and port_separation ask, for the
    tubes the generated designs use."""
    for od in (1.2, 1.6, 2.0, 3.0):
        ports = Ports(tube_od_mm=od)
        assert ports.mouth_open_mm >= ports.mouth_need_mm * (1.0 + WARN_FRACTION)
        assert ports.default_face_spacing_mm >= (ports.tube_od_mm + ports.face_clearance_mm) * (1.0 + WARN_FRACTION)
    # a size the user sets is taken as set
    assert Ports(mouth_width_mm=3.1).mouth_open_mm == 3.1
