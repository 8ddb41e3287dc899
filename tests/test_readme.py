"""The README's worked examples are real designs: they validate, build and pass the design rules."""

from __future__ import annotations

import re
from pathlib import Path

import yaml

from laminate.design.spec import design_from_data
from laminate.layout.build import build_laminate
from laminate.rules import run_rules

README = Path(__file__).resolve().parents[1] / "README.md"


def _examples() -> list[dict]:
    blocks = re.findall(r"```yaml\n(.*?)```", README.read_text(encoding="utf-8"), re.S)
    data = [yaml.safe_load(block) for block in blocks]
    # a fragment showing only the outline form gets a name to stand on its own
    return [d if "name" in d else {"name": "readme_fragment", **d} for d in data]


def test_readme_examples_build_and_pass_the_design_rules():
    examples = _examples()
    assert len(examples) >= 2
    forms = set()
    for data in examples:
        laminate = build_laminate(design_from_data(data, "README.md"))
        failed = [r.rule for r in run_rules(laminate) if r.status == "fail"]
        assert not failed, (data["name"], failed)
        forms.add("chain" if laminate.design.linkage.chain is not None else "outline")
    assert forms == {"chain", "outline"}
