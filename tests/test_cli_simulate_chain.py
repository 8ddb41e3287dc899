"""``laminate simulate`` on a chain: the animation, the live view, determinism and the options
that do not apply."""

from __future__ import annotations

import base64
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import umsgpack
from typer.testing import CliRunner

from laminate.app.cli import app
from test_viewer import _chromium, _descendants, _laminate_pixels, _listening, _screenshot

REPO = Path(__file__).resolve().parents[1]
ARM = REPO / "designs" / "manipulator_3dof.yaml"
SINGLE = REPO / "designs" / "single_joint.yaml"
runner = CliRunner()


@pytest.fixture(scope="module")
def circle_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("sim") / "circle"
    result = runner.invoke(app, ["simulate", str(ARM), "--task", "circle", "--duration", "1", "-o", str(out)])
    assert result.exit_code == 0, result.stderr
    return out


def _commands(html: str) -> list[dict]:
    return [umsgpack.unpackb(base64.b64decode(b)) for b in re.findall(r'^"([A-Za-z0-9+/=]+)",?$', html, flags=re.M)]


def test_simulation_html_draws_the_desired_path_and_the_simulated_motion(circle_run, tmp_path):
    html = (circle_run / "simulation.html").read_text()
    commands = _commands(html)
    paths = [c for c in commands if c["type"] == "set_object" and c["path"].endswith("/desired_path")]
    assert len(paths) == 1
    assert any(c["type"] == "set_animation" for c in commands)
    browser = _chromium()
    if browser is None:
        pytest.skip("Chromium not found: install it with `apt-get install chromium` to run the browser test")
    shot = _screenshot(browser, circle_run / "simulation.html", tmp_path / "sim.png", tmp_path / "profile")
    assert _laminate_pixels(shot) > 0.002 * shot.width * shot.height


def test_chain_runs_repeat_byte_for_byte(circle_run, tmp_path):
    again = tmp_path / "again"
    result = runner.invoke(app, ["simulate", str(ARM), "--task", "circle", "--duration", "1", "-o", str(again)])
    assert result.exit_code == 0, result.stderr
    for name in ("metrics.json", "simulation.html", "joints.png", "tip.png", "pressures.png", "trajectory.csv"):
        assert (again / name).read_bytes() == (circle_run / name).read_bytes(), name


@pytest.mark.parametrize("args, message", [
    ([str(SINGLE), "--radius", "5"], "--radius: not for --task step"),
    ([str(SINGLE), "--view"], "--view: only for chain simulations"),
    # the single-joint model has no gravity: every gravity option is refused there, the default too
    ([str(SINGLE), "--no-gravity"], "--gravity/--no-gravity: only for chain simulations"),
    ([str(SINGLE), "--gravity"], "--gravity/--no-gravity: only for chain simulations"),
    ([str(SINGLE), "--gravity-dir", "0,0,-1.0"], "--gravity-dir: only for chain simulations"),
    ([str(SINGLE), "--gravity-dir", "0,0,0"], "--gravity-dir must be one non-zero vector"),
    ([str(SINGLE), "--estimator", "bayes"], "--estimator: only for chain simulations"),
    ([str(SINGLE), "--controller", "hierarchical", "--voltage", "3,3"], "--voltage: not for --task step with --controller"),
    ([str(ARM), "--task", "circle", "--amplitude", "10"], "--amplitude: not for --task circle"),
    ([str(ARM), "--task", "step", "--step-angle", "500"], "--step-angle: the step: joint 'j1' would go to 500.0 deg"),
    ([str(ARM), "--task", "sine", "--amplitude", "120"], "outside its limits"),
    ([str(ARM), "--feedback", "deterministic"], "single-joint only"),
    ([str(ARM), "--gravity-dir", "0,0,0"], "--gravity-dir"),
])
def test_options_that_do_not_apply_are_refused(tmp_path, args, message):
    result = runner.invoke(app, ["simulate", *args, "--duration", "0.5", "-o", str(tmp_path / "x")])
    assert result.exit_code == 2, result.stdout
    assert message in result.stderr
    assert "Traceback" not in result.stderr + result.stdout
    assert not (tmp_path / "x").exists()


def test_feedback_of_the_true_angle_reaches_the_chain_controllers(tmp_path):
    import json

    runs = {}
    for feedback in ("filter", "true"):
        result = runner.invoke(app, ["simulate", str(ARM), "--task", "sine", "--duration", "1", "--feedback", feedback,
                                     "--json", "-o", str(tmp_path / feedback)])
        assert result.exit_code == 0, result.stderr
        runs[feedback] = json.loads(result.stdout)
    assert runs["true"]["job"]["feedback"] == "true"
    assert runs["true"]["metrics"]["rms_angle_error_rad"] != runs["filter"]["metrics"]["rms_angle_error_rad"]


def test_view_plays_on_loopback_only_until_ctrl_c(tmp_path):
    proc = subprocess.Popen(
        [sys.executable, "-m", "laminate", "simulate", str(ARM), "--task", "circle", "--duration", "0.5", "--view",
         "-o", str(tmp_path / "v")],
        cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    assert proc.stderr is not None
    try:
        url = None
        deadline = time.monotonic() + 120
        while url is None and time.monotonic() < deadline:
            line = proc.stderr.readline()
            if not line:
                break
            match = re.search(r"viewer: (http://\S+)", line)
            url = match.group(1) if match else None
        assert url is not None and url.startswith("http://127.0.0.1:")
        tree = _descendants(proc.pid)
        sockets = _listening(tree)
        assert len(sockets) >= 2 and all(host == "127.0.0.1" for host, _ in sockets), sockets
        assert not (tmp_path / "v" / "simulation.html").exists()  # played live instead
        time.sleep(0.5)
        assert proc.poll() is None  # it keeps playing until stopped
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=30) == 0, proc.stderr.read()
        time.sleep(0.5)
        assert not [pid for pid in tree - {proc.pid} if os.path.exists(f"/proc/{pid}")]
        assert (tmp_path / "v" / "metrics.json").is_file()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
