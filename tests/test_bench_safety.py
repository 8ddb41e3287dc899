"""Every way out of ``laminate run`` ends with every pump at 0 V, where the host can reach the
board: Ctrl-C, SIGTERM, a board gone silent, an angle past a limit, a pouch above its rating. A
board that disappears (the emulator closed) cannot be told anything: the run says so, and the
board holds its last PWM (StandardFirmata has no watchdog; the README asks for a hardware
enable). The scenarios run side by side, each on its own emulated board."""

from __future__ import annotations

import signal
import time
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

from bench_support import (
    Emulator,
    Pace,
    laminate,
    measure_pace,
    pumps_off,
    pumps_running,
    run_stderr,
    run_stdout,
    start_run,
)
from conftest import DESIGNS
from kinematics.bench.experiment import DURATION_S


@dataclass
class Outcome:
    code: int
    stderr: str
    stdout: str
    final_state: dict
    seconds_to_exit: float


def _design(folder: Path, edit) -> Path:
    data = yaml.safe_load((DESIGNS / "single_joint.yaml").read_text())
    edit(data)
    path = folder / "design.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _joint(data: dict) -> dict:
    return data["linkage"]["chain"]["links"][0]["joint"]


def _no_reference_narrow_limits(data: dict) -> None:
    """The design believes the joint stops at +-20 deg (its plant goes to +-90): only the
    estimate can tell the run it has gone past."""
    del data["hardware"]["joints"]["joint"]["reference"]
    _joint(data)["identified"].update(theta_min_deg=-20.0, theta_max_deg=20.0)


WIDE_PLANT = {"joints": {"joint": {"theta_min_deg": -90.0, "theta_max_deg": 90.0}}}


def _low_rating(data: dict) -> None:
    _joint(data)["rated_pressure_kpa"] = 8.0  # 1.16 psi: the program's plateaus go past it


SCENARIOS = {  # name -> (how to edit the design, the plant, emulator options, what ends the run)
    "sigint": (None, None, (), "signal", signal.SIGINT),
    "sigterm": (None, None, (), "signal", signal.SIGTERM),
    "emulator_closed": (None, None, (), "close", None),
    "silent_board": (None, None, ("--silent-after", "4"), "wait", None),
    "estimate_past_limit": (_no_reference_narrow_limits, WIDE_PLANT, (), "wait", None),
    "pressure_above_rating": (_low_rating, None, (), "wait", None),
}


# Real time a scenario takes once its run is going, s: at most the whole program (whatever stops
# it comes before its end), and the 0 V reaching the board's state file.
SCENARIO_S = {"wait": DURATION_S, "pumps_off": 2.0}
BATCH = 3  # three boards at a time: the machine has two cores


@pytest.fixture(scope="module")
def pace(tmp_path_factory) -> Pace:
    root = tmp_path_factory.mktemp("pace")
    program = root / "program.csv"
    done = laminate("experiment", DESIGNS / "single_joint.yaml", "--kind", "identify", "-o", program)
    assert done.returncode == 0, done.stderr
    return measure_pace(DESIGNS / "single_joint.yaml", program, root)


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory, pace) -> dict[str, Outcome]:
    root = tmp_path_factory.mktemp("safety")
    program = root / "program.csv"
    done = laminate("experiment", DESIGNS / "single_joint.yaml", "--kind", "identify", "-o", program)
    assert done.returncode == 0, done.stderr
    out: dict[str, Outcome] = {}
    names = list(SCENARIOS)
    for batch in (names[:BATCH], names[BATCH:]):
        out.update(_scenarios(root, program, batch, pace))
    return out


def _scenarios(root: Path, program: Path, names: list[str], pace: Pace) -> dict[str, Outcome]:
    started = {}
    for name in names:
        edit, plant, options, _, _ = SCENARIOS[name]
        folder = root / name
        folder.mkdir()
        design = _design(folder, edit) if edit else DESIGNS / "single_joint.yaml"
        plant_file = None
        if plant is not None:
            plant_file = folder / "plant.yaml"
            plant_file.write_text(yaml.safe_dump(plant))
        emulator = Emulator(design, folder / "emulator", plant_file, *options)
        run = start_run(design, emulator.port, folder / "run", "--program", program)
        started[name] = (folder, emulator, run)
    out = {}
    try:
        for name, (folder, emulator, run) in started.items():
            how, sig = SCENARIOS[name][3:]
            if how != "wait":  # stop it while it drives its pumps
                assert emulator.wait_for(pumps_running, pace.timeout(0.0, len(names))), name
                time.sleep(1.0)
            begin = time.monotonic()
            if how == "signal":
                assert sig is not None
                run.send_signal(sig)
            elif how == "close":
                emulator.close()
            code = run.wait(timeout=pace.timeout(SCENARIO_S["wait"], len(names)))
            seconds = time.monotonic() - begin
            if how != "close":
                emulator.wait_for(pumps_off, pace.timeout(SCENARIO_S["pumps_off"]))
            out[name] = Outcome(code, run_stderr(folder / "run"), run_stdout(folder / "run"), emulator.state(), seconds)
    finally:
        for _, emulator, run in started.values():
            if run.poll() is None:
                run.kill()
                run.wait()
            emulator.close()
    return out


@pytest.mark.parametrize("name, says", [
    ("sigint", "interrupted (Ctrl-C)"),
    ("sigterm", "terminated (SIGTERM)"),
    ("silent_board", "lost the board: no report from the board for 250 ms"),
    ("estimate_past_limit", "safety stop: joint 'joint': estimate"),
    ("pressure_above_rating", "psi, above its rated 1.16 psi"),
])
def test_every_pump_ends_at_0_v(outcomes, name, says):
    o = outcomes[name]
    assert o.code == 1, o.stderr
    assert says in o.stderr and "every pump was sent 0 V" in o.stderr, o.stderr
    assert pumps_off(o.final_state), o.final_state
    assert "Traceback" not in o.stderr


def test_a_board_that_disappears_is_noticed_and_reported(outcomes, pace):
    o = outcomes["emulator_closed"]
    assert o.code == 1
    assert "lost the board" in o.stderr
    assert "the 0 V could not be sent: the board holds its last PWM; switch off the pump supply" in o.stderr
    # the 250 ms link timeout, then the log and plots are written: not left hanging on a dead port
    assert o.seconds_to_exit < pace.timeout(0.25, BATCH)
    # what the board did last: it was driving its pumps, and nothing told it otherwise
    assert pumps_running(o.final_state)
    assert "Traceback" not in o.stderr


def test_the_log_of_a_stopped_run_is_kept(outcomes, tmp_path_factory):
    o = outcomes["estimate_past_limit"]
    assert "wrote" in o.stdout and "wrote" not in o.stderr  # the report; the stop was an error
