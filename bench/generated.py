"""Check (and optionally build) N generated designs and print how many pass, by family.

Run: ``.venv/bin/python bench/generated.py [N] [--build] [--seed S] [--show K]``.

Each design comes from tests/random_designs.py with ``random.Random(seed + i)``, sized
generously by the rule written there. "Pass" is what ``laminate check`` calls a pass: the
geometry builds, every layer has its laser settings, the joint report is made, and no design
rule fails. With ``--build`` every passing design is also built into a temporary folder (cut
files, settings, previews, sheet, robot model, viewer, plots), as ``laminate build`` does.
Refused designs are listed with their messages, grouped by the message's first words.
"""

from __future__ import annotations

import argparse
import collections
import random
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the design generators (test support)

from laminate.app.joint_report import joints_report
from laminate.design.errors import DesignError
from laminate.design.spec import design_from_data
from laminate.layout.build import build_laminate
from laminate.layout.layers.paths import Laminate
from laminate.rules import run_rules
from random_designs import FAMILIES, random_design_data


def tree_kind(data: dict, laminate: Laminate | None) -> str:
    """A tree's arms, its base and (when built) on how many edges its ports stand."""
    outline = data["linkage"]["outline"]
    arms = {link["name"].split("_")[0] for link in outline["links"] if link["name"] != "hub"}
    rows = "?"
    if laminate is not None:
        rows = str(len({c.port_edge.coords[0] for c in laminate.channels if c.port_edge is not None}))
    return f"{len(arms)} arms, {outline['base']} base, ports on {rows} edge(s)"


def check_one(seed: int, build: bool) -> tuple[str, str, str, str]:
    """(family, outcome, message, tree kind) for the design of ``seed``: outcome pass/refused/rules."""
    from export.settings import setting_rows

    rng = random.Random(seed)
    family = FAMILIES[seed % len(FAMILIES)]
    data = random_design_data(rng, family)
    kind = tree_kind(data, None) if family == "tree" else ""
    try:
        design = design_from_data(data, f"<seed {seed}>")
        laminate = build_laminate(design)
        setting_rows(laminate)
        joints_report(design)
    except DesignError as err:
        return family, "refused", err.problems[0].message, kind
    except Exception as err:  # noqa: BLE001 - a crash is counted and shown, not hidden
        return family, "crash", f"{type(err).__name__}: {err}", kind
    kind = tree_kind(data, laminate) if family == "tree" else ""
    failed = [r for r in run_rules(laminate) if r.status == "fail"]
    if failed:
        return family, "rules", "; ".join(f"{r.rule}: {r.message} ({r.where})" for r in failed), kind
    if build:
        from laminate.app.pipeline import BuildContext, write_outputs

        with tempfile.TemporaryDirectory() as folder:
            write_outputs(BuildContext(laminate), Path(folder))
    return family, "pass", "", kind


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("n", nargs="?", type=int, default=500)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--build", action="store_true")
    parser.add_argument("--show", type=int, default=3, help="examples shown per message group")
    args = parser.parse_args()
    t0 = time.perf_counter()
    outcomes: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    groups: dict[str, list[tuple[int, str]]] = collections.defaultdict(list)
    trees: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    for i in range(args.n):
        seed = args.seed + i
        family, outcome, message, kind = check_one(seed, args.build)
        outcomes[family][outcome] += 1
        if kind:
            trees[kind][outcome] += 1
        if outcome != "pass":
            key = " ".join(message.replace("'", "").split()[:5])
            groups[f"{outcome}: {key}"].append((seed, message))
    elapsed = time.perf_counter() - t0
    total: collections.Counter[str] = collections.Counter()
    print(f"{'family':>8} {'designs':>8} {'pass':>6} {'refused':>8} {'rules':>6} {'crash':>6} {'pass %':>7}")
    for family in FAMILIES:
        c = outcomes[family]
        total.update(c)
        n = sum(c.values())
        print(f"{family:>8} {n:>8} {c['pass']:>6} {c['refused']:>8} {c['rules']:>6} {c['crash']:>6} "
              f"{100 * c['pass'] / max(n, 1):>7.1f}")
    n = sum(total.values())
    print(f"{'all':>8} {n:>8} {total['pass']:>6} {total['refused']:>8} {total['rules']:>6} {total['crash']:>6} "
          f"{100 * total['pass'] / max(n, 1):>7.1f}")
    print("\ntrees by kind: designs, passed")
    for kind, c in sorted(trees.items()):
        print(f"  {kind:<48} {sum(c.values()):>4} {c['pass']:>4}")
    print(f"\n{elapsed:.1f} s ({1000 * elapsed / max(n, 1):.0f} ms per design{', with full builds' if args.build else ''})")
    for key, items in sorted(groups.items(), key=lambda kv: -len(kv[1])):
        print(f"\n[{len(items)}] {key}")
        for seed, message in items[: args.show]:
            print(f"   seed {seed}: {message[:400]}")


if __name__ == "__main__":
    main()
