"""The bench commands on bad input (file, field and line, exit 2, nothing written), the host
loop's guarantees, generated benches, and the in-place patch of a design's identified blocks."""

from __future__ import annotations

import math
import threading

import numpy as np
import pytest
import yaml

from bench_support import laminate
from conftest import DESIGNS
from design_examples import chain_data, hardware_data
from kinematics.bench.conditioning import conditioning_of
from kinematics.bench.experiment import DURATION_S, identification_program
from kinematics.bench.firmata_device import StandardFirmata
from kinematics.bench.link import BoardLink, Frame, LinkLost
from kinematics.bench.model import bench_model
from kinematics.bench.plant_file import PlantFile
from kinematics.bench.program import read_program
from kinematics.bench.runner import Command, Limits, run_loop
from kinematics.bench.virtual_plant import VirtualPlant, truth_of
from laminate.app.design_edit import patched_text, write_identified
from laminate.design.errors import DesignError
from laminate.design.spec import design_from_data, load_design

SINGLE = DESIGNS / "single_joint.yaml"


def test_emulate_refuses_a_bad_plant_file_with_its_line(tmp_path):
    plant = tmp_path / "plant.yaml"
    plant.write_text("joints:\n  joint:\n    c_k0_nm_per_rad_psi: -1\n    stiffness: 3\n  elbow: {}\n")
    done = laminate("emulate", SINGLE, "--plant", plant)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert f"{plant}:3: joints.joint.c_k0_nm_per_rad_psi: Input should be greater than 0" in done.stderr
    assert f"{plant}:4: joints.joint.stiffness: unknown key 'stiffness'" in done.stderr
    plant.write_text("joints:\n  elbow: {theta_max_deg: 30}\n")
    done = laminate("emulate", SINGLE, "--plant", plant)
    assert done.returncode == 2 and "no joint 'elbow' in the design; its joints are joint" in done.stderr


def test_bench_commands_need_the_hardware_section(tmp_path):
    data = yaml.safe_load(SINGLE.read_text())
    del data["hardware"]
    design = tmp_path / "bare.yaml"
    design.write_text(yaml.safe_dump(data))
    for args in (("emulate", design), ("experiment", design, "--kind", "identify", "-o", tmp_path / "p.csv"),
                 ("run", design, "--port", "/dev/null", "--task", "sine", "-o", tmp_path / "out")):
        done = laminate(*args)
        assert done.returncode == 2 and "needs the design's hardware: section" in done.stderr, args
    assert not (tmp_path / "p.csv").exists() and not (tmp_path / "out").exists()


def test_run_refuses_before_touching_a_port(tmp_path):
    program = tmp_path / "p.csv"
    program.write_text("t_s,joint_v_top_v,joint_v_bottom_v\n0,1,1\n0.5,13,1\n")
    cases = [
        (("--task", "sine", "--program", program), "give exactly one of --task"),
        (("--program", program), f"{program}:3: pump voltage 13 V outside [0, 12] V"),
        (("--task", "step", "--amplitude", "100"), "--amplitude: joint 'joint' would go to [100.0, 100.0] deg"),
        (("--task", "sine", "--duration", "0"), "--duration must be in (0, 3600] s"),
    ]
    for args, says in cases:
        done = laminate("run", SINGLE, "--port", "/dev/null", "-o", tmp_path / "out", *args)
        assert done.returncode == 2 and says in done.stderr, (args, done.stderr)
    done = laminate("run", SINGLE, "--port", str(tmp_path / "no-such-port"), "--task", "sine", "-o", tmp_path / "out")
    assert done.returncode == 2 and "cannot open the board on" in done.stderr
    assert not (tmp_path / "out").exists()


def test_programs_are_read_with_located_errors(tmp_path):
    path = tmp_path / "p.csv"
    path.write_text("t_s,joint_v_top_v\n0,1\n")
    with pytest.raises(DesignError, match="missing column"):
        read_program(path, ("joint",), 12.0)
    path.write_text("t_s,joint_v_top_v,joint_v_bottom_v\n0,1,1\n0,2,2\n")
    with pytest.raises(DesignError) as err:
        read_program(path, ("joint",), 12.0)
    assert err.value.problems[0].line == 3 and "must increase" in err.value.problems[0].message


def test_experiment_writes_a_program_and_replaces_only_its_own(tmp_path):
    target = tmp_path / "program.csv"
    done = laminate("experiment", SINGLE, "--kind", "identify", "-o", target)
    assert done.returncode == 0, done.stderr
    program = read_program(target, ("joint",), 12.0)
    assert program.duration_s == pytest.approx(DURATION_S) and program.volts.max() <= 12.0 and program.volts.min() >= 0.0
    assert laminate("experiment", SINGLE, "--kind", "identify", "-o", target, "--duration", "30").returncode == 0
    assert read_program(target, ("joint",), 12.0).duration_s == pytest.approx(30.0)
    notes = tmp_path / "notes.csv"
    notes.write_text("my data\n")
    done = laminate("experiment", SINGLE, "--kind", "identify", "-o", notes)
    assert done.returncode == 2 and "not a program laminate wrote" in done.stderr
    assert notes.read_text() == "my data\n"


@pytest.mark.parametrize("n", [1, 2, 3])
def test_generated_benches_validate_emulate_and_get_a_program(n):
    data = chain_data(n)
    names = [link["joint"]["name"] for link in data["linkage"]["chain"]["links"]]
    data["hardware"] = hardware_data(names)
    design = design_from_data(data)
    model = bench_model(design)
    assert model.hardware.burst_s() * 1e3 < model.hardware.sampling_interval_ms
    truth = truth_of(model, PlantFile())
    plant = VirtualPlant(truth, model.conditioning, np.random.default_rng(0))
    device = StandardFirmata(model.hardware.pins, plant.read_adc)
    device.boot()
    program = identification_program(n, model.hardware.supply_v)
    for volts in program.volts[:200]:
        for _ in range(10):
            plant.step(volts)
    assert np.all(np.isfinite(plant.q)) and np.all(plant.pressure_psi > 0)
    channels = model.hardware.analog_channels()
    assert all(0 < plant.read_adc(c) < 1023 for c in channels)
    with pytest.raises(ValueError, match="cannot wire"):
        hardware_data([f"j{i}" for i in range(4)])


class ScriptedLink:
    """Frames as a board sends them, then silence; records every duty written."""

    def __init__(self, counts: np.ndarray, frames: int) -> None:
        self.counts, self.left = counts, frames
        self.written: list[np.ndarray] = []
        self.zeroed = threading.Event()
        self.seq = 0

    def latest_seq(self) -> int:
        return self.seq

    def frames(self, after: int, timeout_s: float) -> list[Frame]:
        if self.left == 0:
            raise LinkLost("no report")
        self.left -= 1
        self.seq += 1
        return [Frame(self.counts, 0.0, self.seq)]

    def write_duty(self, duty: np.ndarray) -> None:
        self.written.append(np.array(duty))

    def all_off(self) -> bool:
        self.zeroed.set()
        return True


def _loop_parts():
    design = load_design(SINGLE)
    model = bench_model(design)
    counts = np.full(16, 103)  # 0.5 V: the sensors' offset, 0 psi
    counts[4] = 512  # the reference at 2.5 V: 0 deg
    estimators = list(model.estimators)
    limits = Limits(np.array([-math.pi / 2]), np.array([math.pi / 2]), math.radians(5.0), np.array([5.0]), 6.0)
    return model, counts, estimators, limits


def test_the_loop_caps_voltages_at_the_supply_and_zeroes_the_pumps_on_a_lost_link():
    model, counts, estimators, limits = _loop_parts()

    class Greedy:
        duration_s = 10.0

        def __call__(self, t_s, theta, pressure):
            return Command(np.full((1, 2), 50.0), np.zeros(1), np.zeros(1), np.zeros((1, 2)), np.zeros(1))

    link = ScriptedLink(counts, frames=5)
    outcome = run_loop(link, model.names, model.conditioning, estimators, Greedy(), limits, 0.004, 0.25)
    assert outcome.stop_reason is not None
    assert outcome.stop_reason.startswith("lost the board") and link.zeroed.is_set()
    assert all(np.all(d <= 1.0) for d in link.written)  # 6 V supply: full duty, never more
    assert np.all(np.array(outcome.record.volts) == 6.0)


def test_the_loop_zeroes_the_pumps_when_anything_goes_wrong():
    model, counts, estimators, limits = _loop_parts()

    class Broken:
        duration_s = 10.0

        def __call__(self, t_s, theta, pressure):
            raise RuntimeError("a bug in a controller")

    link = ScriptedLink(counts, frames=5)
    with pytest.raises(RuntimeError, match="a bug"):
        run_loop(link, model.names, model.conditioning, estimators, Broken(), limits, 0.004, 0.25)
    assert link.zeroed.is_set()


def test_conditioning_round_trips_counts_within_one_count():
    model = bench_model(load_design(SINGLE))
    c = conditioning_of(model.hardware, list(model.names))
    for volts in np.linspace(0.01, 4.99, 97):
        assert abs(float(c.volts(c.counts(volts))) - volts) <= 5.0 / 1024
    assert c.pressure_psi(np.array([0.1]))[0] == 0.0  # below the sensor's offset: no vacuum
    assert c.reference_rad(0, c.reference_volts(0, 0.7)) == pytest.approx(0.7)


def test_patching_identified_blocks_keeps_comments_and_refuses_an_invalid_result(tmp_path):
    design_path = tmp_path / "single_joint.yaml"
    design_path.write_text(SINGLE.read_text())
    design = load_design(design_path)
    text = patched_text(design, design_path.read_text(), {"joint": {"c_k0_nm_per_rad_psi": 0.61234567,
                                                                     "pump": {"a_p_psi_per_v": [[0.25, 0.0], [0.01, 0.26]]}}})
    lines = text.splitlines()
    assert "            c_k0_nm_per_rad_psi: 0.6123" in lines
    assert "              a_p_psi_per_v: [[0.25, 0.0], [0.01, 0.26]]" in lines
    # the comment above hardware: stays above it
    assert lines[lines.index("hardware:") - 1].startswith("# Mounted with the joint axis vertical")
    with pytest.raises(DesignError, match="would make the design invalid"):
        write_identified(design, {"joint": {"theta_min_deg": 120.0}})  # above theta_max: invalid
    assert design_path.read_text() == SINGLE.read_text()
    write_identified(design, {"joint": {"theta_min_deg": -50.0}})
    identified = load_design(design_path).joints[0].identified
    assert identified is not None and identified.theta_min_deg == -50.0


def test_a_failed_write_to_the_board_is_a_lost_link():
    """A board unplugged between two frames fails the next PWM write before the frames stop: the
    run must take the lost-link way out (pumps off, "lost the board"), not an unexpected error."""
    import serial

    class GonePin:
        def write(self, value: float) -> None:
            raise serial.SerialException("write failed: [Errno 5] Input/output error")

    link = object.__new__(BoardLink)  # the pins only: no port to open
    link.pumps = [GonePin(), GonePin()]
    with pytest.raises(LinkLost, match="writing to the board failed"):
        link.write_duty(np.array([0.5, 0.5]))


class LateLink(ScriptedLink):
    """A board at 250 Hz whose first ``queued`` frames were waiting when the loop started: they
    reach the loop in one bunch, host-stamped together, then one a period; a frame now and then is
    lost on the way."""

    def __init__(self, counts: np.ndarray, frames: int, queued: int, lost_every: int) -> None:
        super().__init__(counts, frames)
        self.queued, self.lost_every = queued, lost_every

    def frames(self, after: int, timeout_s: float) -> list[Frame]:
        if self.left <= 0:
            raise LinkLost("no report")
        batch = self.queued if self.seq == 0 else 1
        self.left -= batch
        out = []
        for _ in range(batch):
            self.seq += 1 + (self.seq % self.lost_every == self.lost_every - 1)
            host_s = 1.0 + (self.queued if batch > 1 else self.seq) * 0.004
            out.append(Frame(self.counts, host_s, self.seq))
        return out


def test_the_loop_rate_is_the_boards_frames_over_the_boards_time_not_the_catch_up():
    from kinematics.bench.timing import timing_metrics

    model, counts, estimators, limits = _loop_parts()

    class Idle:
        duration_s = 10.0

        def __call__(self, t_s, theta, pressure):
            return Command(np.zeros((1, 2)), np.zeros(1), np.zeros(1), np.zeros((1, 2)), np.zeros(1))

    link = LateLink(counts, frames=500, queued=60, lost_every=50)
    record = run_loop(link, model.names, model.conditioning, estimators, Idle(), limits, 0.004, 0.25).record
    timing = timing_metrics(record, [], model.hardware)
    span_s = (link.seq - 1) * 0.004  # the board's time from the first frame to the last
    assert timing["loop_rate_hz"] == pytest.approx((len(record.t_s) - 1) / span_s)
    assert 240.0 < timing["loop_rate_hz"] < 250.0  # one frame in 50 lost: below the board's 250 Hz, never above
    host = np.array(record.received_s)
    assert (host.size - 1) / (host[-1] - host[0]) > 260.0  # what counting the catch-up on the host's clock reads
    assert timing["answers_per_s"] < timing["loop_rate_hz"]  # the bunch got one answer


def test_check_says_when_the_analog_inputs_leave_no_reference_and_offers_the_calibration_order(tmp_path):
    import json

    data = chain_data(4)
    names = [link["joint"]["name"] for link in data["linkage"]["chain"]["links"]]
    data["hardware"] = hardware_data(names, reference=False)  # 4 x 4 inputs: all 16 of the Mega
    path = tmp_path / "arm.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    done = laminate("check", path, "--json")
    assert done.returncode in (0, 2), done.stderr
    advice = json.loads(done.stdout)["calibration"]
    assert "all 16 analog inputs of the arduino_mega are in use" in advice
    assert f"in this order: {', '.join(names)}" in advice and "the design's sensor lines and limits as given" in advice
    three = chain_data(3)
    three["hardware"] = hardware_data([link["joint"]["name"] for link in three["linkage"]["chain"]["links"]])
    path.write_text(yaml.safe_dump(three, sort_keys=False))
    assert json.loads(laminate("check", path, "--json").stdout)["calibration"] is None  # a reference on every joint
