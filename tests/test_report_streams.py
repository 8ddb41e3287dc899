"""The human report of a command goes to stdout (``laminate check d.yaml | less`` shows it), errors
and warnings to stderr; a report piped or written to a file is laid out in full (no cell cut to
80 columns with "…"), and ``--width N`` lays it out N columns wide."""

from __future__ import annotations

import json
import subprocess
import sys

import yaml
from typer.testing import CliRunner

from conftest import DESIGNS, REPO
from design_examples import chain_data
from laminate.app.cli import app

runner = CliRunner()
LONG_NAME = "a_joint_name_far_too_long_to_fit_its_column"


def _wide_chain(tmp_path, joints: int = 6):
    """A generated chain whose first joint's name alone is wider than the joints table's column."""
    data = chain_data(joints)
    data["linkage"]["chain"]["links"][0]["joint"]["name"] = LONG_NAME
    path = tmp_path / "wide.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _piped(*args: str) -> subprocess.CompletedProcess[str]:
    """The command as a shell pipe runs it: stdout and stderr pipes, not terminals."""
    return subprocess.run([sys.executable, "-m", "laminate", *args], capture_output=True, text=True, cwd=REPO,
                          check=False)


def test_check_reports_on_stdout_and_keeps_stderr_for_errors():
    res = runner.invoke(app, ["check", str(DESIGNS / "manipulator_3dof.yaml")])
    assert res.exit_code == 0, res.output
    assert res.stderr == ""
    assert "manipulator_3dof: joints" in res.stdout and "manipulator_3dof: design rules" in res.stdout
    assert "is a valid design" in res.stdout


def test_a_failed_check_prints_its_report_on_stdout_and_the_error_on_stderr(tmp_path):
    data = yaml.safe_load((DESIGNS / "single_joint.yaml").read_text())
    data.setdefault("fixtures", {}).update(frame_margin_mm=3.4)  # alignment holes too near the sheet edge
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    report = json.loads(runner.invoke(app, ["check", str(path), "--json"]).stdout)
    failed = [r["rule"] for r in report["rules"] if r["status"] == "fail"]
    assert failed, "the design fails a rule"
    res = runner.invoke(app, ["check", str(path)])
    assert res.exit_code == 2
    assert res.stderr.startswith("error:") and f"fails design rules: {', '.join(failed)}" in res.stderr
    assert "design rules" in res.stdout and "fails design rules" not in res.stdout


def test_build_and_simulate_report_on_stdout(tmp_path):
    design = DESIGNS / "single_joint.yaml"
    built = runner.invoke(app, ["build", str(design), "-o", str(tmp_path / "b")])
    assert built.exit_code == 0 and built.stderr == "", built.stderr
    assert built.stdout == f"built single_joint into {tmp_path / 'b'}\n"
    run = runner.invoke(app, ["simulate", str(design), "--duration", "1", "-o", str(tmp_path / "s")])
    assert run.exit_code == 0, run.output
    assert "rms_angle_error_rad" in run.stdout and f"wrote {tmp_path / 's'}" in run.stdout
    assert "rms_angle_error_rad" not in run.stderr
    assert all(line.startswith("warning:") for line in run.stderr.splitlines()), run.stderr  # only warnings there
    as_json = runner.invoke(app, ["simulate", str(design), "--duration", "1", "--json", "-o", str(tmp_path / "j"),
                                  "--force"])
    assert json.loads(as_json.stdout)["metrics"]["rms_angle_error_rad"] > 0  # nothing but the JSON on stdout


def test_a_piped_report_is_not_cut(tmp_path):
    path = _wide_chain(tmp_path)
    done = _piped("check", str(path))
    assert done.returncode == 0, done.stderr
    report = json.loads(_piped("check", str(path), "--json").stdout)
    lines = done.stdout.splitlines()
    assert "…" not in done.stdout
    assert max(len(line.rstrip()) for line in lines) > 80, "wider than a terminal's 80 columns"
    for rule in report["rules"]:  # each rule's line carries its whole where
        assert any(line.startswith(rule["rule"] + " ") and rule["where"] in line for line in lines), rule["rule"]
    rows = [line for line in lines if "→" in line]
    assert len(rows) == len(report["joints"]) and rows[0].startswith(LONG_NAME + " ")


def test_width_lays_the_report_out_that_wide(tmp_path):
    path = _wide_chain(tmp_path)
    done = _piped("check", str(path), "--width", "72")
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert max(len(line) for line in lines) <= 72
    assert "…" in done.stdout, "cells that do not fit are shortened"
    assert sum("→" in line for line in lines) == 6, "still one line per joint"
