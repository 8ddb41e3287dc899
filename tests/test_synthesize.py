"""``laminate synthesize``: the shipped tasks are synthesised with small budgets to designs that
meet every target, checked again here with the kinematics library (inverse kinematics, the static
load with the payload); the designs are ordinary design files that ``check``, ``build`` and
``simulate`` take, and ``simulate`` reproduces the study's numbers to the digit; a study resumes
from its storage; the search runs on two Dask workers and gives the same trials on one."""

from __future__ import annotations

import csv
import json
import random
import shlex
from pathlib import Path

import ezdxf
import numpy as np
import optuna
import pytest
from typer.testing import CliRunner

from kinematics.plant.constants import gravity_vector
from kinematics.robot.chain import build_chain
from kinematics.sim.design_plant import chain_model
from kinematics.sim.feasibility import FEEDFORWARD_HEADROOM
from kinematics.sim.placement import least_loaded_ik, working_configuration
from laminate.app.cli import app
from laminate.app.synthesis.task import load_task
from laminate.app.synthesis.trial import STAGES, run_trial, with_payload
from laminate.design.spec import load_design
from laminate.layout.build import build_laminate

REPO = Path(__file__).resolve().parents[1]
TASKS = REPO / "tasks"
runner = CliRunner()
BUDGET = 24


def _synthesize(task: Path, out: Path, *extra: str) -> Path:
    result = runner.invoke(app, ["synthesize", str(task), "-o", str(out), *extra])
    assert result.exit_code == 0, result.stderr
    return out


@pytest.fixture(scope="module")
def reach_run(tmp_path_factory) -> Path:
    """The reach-and-hold task on two Dask workers."""
    return _synthesize(TASKS / "reach_hold_chain.yaml", tmp_path_factory.mktemp("syn") / "reach",
                       "--trials", str(BUDGET), "--workers", "2")


@pytest.fixture(scope="module")
def track_run(tmp_path_factory) -> Path:
    return _synthesize(TASKS / "track_circle_chain.yaml", tmp_path_factory.mktemp("syn") / "track",
                       "--trials", str(BUDGET), "--workers", "2")


def _rows(out: Path) -> list[dict[str, str]]:
    with (out / "pareto.csv").open(newline="") as f:
        return list(csv.DictReader(f))


def _meets_targets(task_file: Path, design_file: Path) -> None:
    """Every target reached within the tolerance and held with the payload, by the library."""
    task = load_task(task_file)
    laminate = build_laminate(load_design(design_file))
    model = chain_model(laminate, build_chain(laminate))
    chain = model.chain
    strength = model.strength(gravity_vector(True, task.gravity_direction))
    loaded = with_payload(strength, chain.frame_id(chain.end_effector_frame), task.payload_kg)
    q_work = working_configuration(chain, strength)
    for point in task.targets.points_mm:
        found = least_loaded_ik(chain, np.asarray(point) * 1e-3, q_work, strength, task.targets.tolerance_mm * 1e-3)
        assert found.success and found.error_m * 1e3 <= task.targets.tolerance_mm
        assert np.all(chain.lower_rad - 1e-9 <= found.q) and np.all(found.q <= chain.upper_rad + 1e-9)
        assert np.max(np.abs(loaded.static_load_ratio(found.q))) <= FEEDFORWARD_HEADROOM


@pytest.mark.parametrize("fixture, task", [("reach_run", "reach_hold_chain.yaml"), ("track_run", "track_circle_chain.yaml")])
def test_each_task_is_synthesised_to_a_design_that_meets_every_target(fixture, task, request):
    out = request.getfixturevalue(fixture)
    rows = _rows(out)
    assert rows, (out / "report.md").read_text()
    for row in rows:
        _meets_targets(TASKS / task, out / row["design"])
    assert sorted(p.name for p in out.iterdir()) == ["chosen", "designs", "manifest.json", "pareto.csv", "pareto.png",
                                                       "report.md", "study.db"]


def test_check_build_and_simulate_agree_with_the_study(reach_run, tmp_path):
    row = _rows(reach_run)[0]
    design = reach_run / row["design"]
    assert runner.invoke(app, ["check", str(design)]).exit_code == 0
    build = runner.invoke(app, ["build", str(design), "-o", str(tmp_path / "build")])
    assert build.exit_code == 0, build.stderr
    cuts = sorted((tmp_path / "build" / "cut").glob("*.dxf"))
    assert cuts and all(len(ezdxf.readfile(path).modelspace()) > 0 for path in cuts)
    args = shlex.split(row["simulate"])[1:]
    args[1] = str(reach_run / args[1])
    result = runner.invoke(app, [*args, "-o", str(tmp_path / "sim"), "--json"])
    assert result.exit_code == 0, result.stderr
    metrics = json.loads(result.stdout)["metrics"]
    assert repr(metrics["rms_tip_error_mm"]) == row["tracking_mm"] == row["rms_tip_error_mm"]
    assert repr(metrics["max_tip_error_mm"]) == row["max_tip_error_mm"]
    chosen = json.loads((reach_run / "chosen" / "metrics.json").read_text())["metrics"]
    assert chosen["rms_tip_error_mm"] == metrics["rms_tip_error_mm"]


def test_the_report_counts_every_trial_by_the_stage_it_failed(reach_run):
    study = optuna.load_study(study_name="reach_hold", storage=f"sqlite:///{reach_run / 'study.db'}")
    assert len(study.trials) == BUDGET
    text = (reach_run / "report.md").read_text()
    for stage in STAGES + (None,):
        n = sum(t.user_attrs["failed_stage"] == stage for t in study.trials)
        label = "(none: feasible)" if stage is None else stage
        assert (f"| {label} | {n} |" in text) == (n > 0 or stage is None)
    for t in study.trials:  # a failure is a violation with a size at its stage, 0 before it
        v = t.user_attrs["violations"]
        stage = t.user_attrs["failed_stage"]
        k = STAGES.index(stage) if stage is not None else len(STAGES)
        assert all(x == 0.0 for x in v[:k]) and all(x > 0.0 for x in v[k:])


def test_the_circle_task_reproduces_and_tracks(track_run, tmp_path):
    row = _rows(track_run)[0]
    args = shlex.split(row["simulate"])[1:]
    assert args[args.index("--task") + 1] == "circle"
    args[1] = str(track_run / args[1])
    result = runner.invoke(app, [*args, "-o", str(tmp_path / "sim"), "--json"])
    assert result.exit_code == 0, result.stderr
    assert repr(json.loads(result.stdout)["metrics"]["rms_tip_error_mm"]) == row["tracking_mm"]


def test_storage_resumes_the_study(tmp_path):
    db = f"sqlite:///{tmp_path / 'shared.db'}"
    task = TASKS / "reach_hold_chain.yaml"
    _synthesize(task, tmp_path / "a", "--trials", "2", "--workers", "1", "--storage", db)
    first = optuna.load_study(study_name="reach_hold", storage=db).trials
    _synthesize(task, tmp_path / "b", "--trials", "5", "--workers", "1", "--storage", db)
    again = optuna.load_study(study_name="reach_hold", storage=db).trials
    assert len(first) == 2 and len(again) == 5
    assert [t.params for t in again[:2]] == [t.params for t in first]
    assert "budget 5 trials, 3 scored by this run" in (tmp_path / "b" / "report.md").read_text()
    assert not (tmp_path / "b" / "study.db").exists()


def test_a_seeded_search_is_the_same_on_one_worker_and_two(tmp_path):
    db = {n: f"sqlite:///{tmp_path / f'{n}.db'}" for n in (1, 2)}
    for n in (1, 2):
        _synthesize(TASKS / "reach_hold_chain.yaml", tmp_path / str(n), "--trials", "4", "--workers", str(n),
                    "--storage", db[n], "--seed", "3")
    one, two = (optuna.load_study(study_name="reach_hold", storage=db[n]).trials for n in (1, 2))
    assert [t.params for t in one] == [t.params for t in two]
    assert [t.values for t in one] == [t.values for t in two]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_trial_scores_a_generated_chain_past_its_layout_without_writing_files(tmp_path, monkeypatch, seed):
    from random_designs import random_design_data

    monkeypatch.chdir(tmp_path)
    task = load_task(TASKS / "reach_hold_chain.yaml")
    result = run_trial(task, random_design_data(random.Random(seed), "chain"))
    assert result.failed_stage not in ("validation", "layout"), result.message  # generated chains lay out
    assert len(result.violations) == len(STAGES)
    assert result.feasible == (result.failed_stage is None) and result.feasible == (max(result.violations) == 0.0)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("text, where", [
    ("name: t\nfamily: chain\nsheet_mm: [100, 100]\ntargets: {points_mm: [[1, 2, 3]]}\nobjectives: [tracking_mm]\n",
     ":1: joints: the chain family needs a joint count"),
    ("name: t\nfamily: chain\njoints: 2\nsheet_mm: [100, 100]\ntargets: {points_mm: [[1, 2, 3]]}\n"
     "objectives: [tracking_mm, aperture_mm]\n", ":6: objectives[1]: aperture_mm measures a gripper"),
    ("name: t\nfamily: chain\njoints: 2\nsheet_mm: [100, 100]\ntargets: {points_mm: [[1, 2, 3]], tolerance: 1}\n"
     "objectives: [tracking_mm]\n", ":5: targets.tolerance: unknown key 'tolerance'"),
])
def test_a_bad_task_is_one_located_line_and_exit_2(tmp_path, text, where):
    path = tmp_path / "task.yaml"
    path.write_text(text)
    result = runner.invoke(app, ["synthesize", str(path), "-o", str(tmp_path / "out")])
    assert result.exit_code == 2
    assert f"{path}{where}" in result.stderr
    assert "Traceback" not in result.stderr and not (tmp_path / "out").exists()


def test_the_template_family_sets_each_varied_field_and_refuses_a_path_to_no_number(tmp_path):
    from laminate.app.synthesis.families import load_template, template_design
    from laminate.design.errors import DesignError

    task_file = TASKS / "template_manipulator.yaml"
    task = load_task(task_file)
    template = load_template(task, str(task_file))
    params = {path: low + 1.0 for path, (low, _high) in task.vary.items()}
    data = template_design(task, template, optuna.trial.FixedTrial(params), "m3_test")
    design = load_design(REPO / "designs" / "manipulator_3dof.yaml")
    links = data["linkage"]["chain"]["links"]
    assert [link["length_mm"] for link in links] == [29.0, 31.0, 29.0]
    assert [link["joint"]["pouch"]["length_mm"] for link in links] == [7.0, 7.0, 7.0]
    assert data["hardware"] == template["hardware"] and len(design.joints) == len(links)  # the rest as it was
    bad = tmp_path / "task.yaml"
    bad.write_text(task_file.read_text().replace("links[2].length_mm", "links[2].lenght_mm")
                   .replace("../designs/", f"{REPO}/designs/"))
    with pytest.raises(DesignError, match=r"vary\.linkage\.chain\.links\[2\]\.lenght_mm: .* names no number"):
        load_template(load_task(bad), str(bad))
