"""Generated designs: chains, hub-and-arm trees and polygon outlines drawn by Hypothesis through
random_designs.py (each sized generously by the rule written there) pass
``laminate check`` and keep every geometry invariant of :mod:`invariants`.

The examples are derandomized (the same on every run, so ``make test`` is repeatable) and few
per family, so the file stays quick; ``bench/generated.py`` runs hundreds for the numbers.
A failure shrinks to the smallest design that still breaks, and Hypothesis prints the draws.
"""

from __future__ import annotations

import json
import os
import random
from typing import Any

import pytest
from hypothesis import HealthCheck, given, note, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from invariants import check_laminate
from laminate.app.cli import app
from laminate.design.spec import design_from_data
from laminate.layout.build import build_laminate
from random_designs import random_design_data

# Examples per family; LAMINATE_GENERATED_EXAMPLES=500 runs a thorough search.
EXAMPLES_PER_FAMILY = int(os.environ.get("LAMINATE_GENERATED_EXAMPLES", "30"))
SETTINGS = settings(
    max_examples=EXAMPLES_PER_FAMILY,
    derandomize=True,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
    database=None,
)


def _check(data: dict[str, Any]) -> None:
    note(json.dumps(data))
    laminate = build_laminate(design_from_data(data, f"<{data['name']}>"))
    check_laminate(laminate)


@pytest.mark.parametrize("family", ["chain", "tree", "polygon"])
def test_generated_designs_build_and_keep_every_invariant(family):
    @SETTINGS
    @given(rng=st.randoms(use_true_random=False))
    def run(rng: random.Random) -> None:
        _check(random_design_data(rng, family))

    run()


def test_a_generated_design_passes_laminate_check(tmp_path):
    """The command line agrees: ``laminate check`` exits 0 on a generated design of each family."""
    import yaml

    for seed, family in enumerate(("chain", "tree", "polygon")):
        data = random_design_data(random.Random(1000 + seed), family)
        path = tmp_path / f"{family}.yaml"
        path.write_text(yaml.safe_dump(data, sort_keys=False))
        result = CliRunner().invoke(app, ["check", str(path), "--json"])
        assert result.exit_code == 0, result.output
        assert json.loads(result.stdout)["ok"] is True
