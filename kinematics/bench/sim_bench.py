"""The bench on a simulated clock: ``laminate run``'s own loop (:func:`kinematics.bench.runner.run_loop`,
its safety checks and its command sources) against the emulator's plant
(:class:`kinematics.bench.virtual_plant.VirtualPlant`) with no serial link and no real time.

Each frame the board's sampling interval passes in plant steps under the pump voltages last
written (the PWM duty times the supply, quantised to the 8-bit PWM as StandardFirmata writes it),
then every analog input the hardware section wires is read through the ADC. What it leaves out of
a real run: the link's delay and jitter (the loop's answer reaches the pumps before the next
frame), which the bench's real-time tests cover. For studies over many plants (an identification
on plants the tool was not told) in seconds each.
"""

from __future__ import annotations

import math

import numpy as np

from kinematics.bench.link import Frame
from kinematics.bench.log import Log, log_of
from kinematics.bench.model import BenchModel
from kinematics.bench.plant_file import PlantFile
from kinematics.bench.program import Program
from kinematics.bench.runner import Outcome, run_loop
from kinematics.bench.virtual_plant import PLANT_DT_S, Truth, VirtualPlant

PWM_STEPS = 255  # StandardFirmata's analogWrite: 8 bits


class SimulatedBoard:
    """A board whose frames are made on demand: each call to :meth:`frames` advances the plant by
    one sampling interval. Implements :class:`kinematics.bench.runner.Board`."""

    def __init__(self, model: BenchModel, plant: VirtualPlant) -> None:
        self.plant = plant
        self.supply_v = model.hardware.supply_v
        self.channels = model.hardware.analog_channels()
        self.analog_count = model.hardware.pins.analog_count
        self.substeps = max(1, round(model.hardware.sampling_interval_ms * 1e-3 / PLANT_DT_S))
        self.volts = np.zeros((len(model.names), 2))
        self.seq = 0

    def latest_seq(self) -> int:
        return self.seq

    def frames(self, after: int, timeout_s: float) -> list[Frame]:
        for _ in range(self.substeps):
            self.plant.step(self.volts)
        counts = np.full(self.analog_count, -1, dtype=np.int64)
        for channel in self.channels:
            counts[channel] = self.plant.read_adc(channel)
        self.seq += 1
        return [Frame(counts, self.seq * self.substeps * PLANT_DT_S, self.seq)]

    def write_duty(self, duty: np.ndarray) -> None:
        steps = np.round(np.clip(np.asarray(duty, dtype=float), 0.0, 1.0) * PWM_STEPS) / PWM_STEPS
        self.volts = steps.reshape(-1, 2) * self.supply_v

    def all_off(self) -> bool:
        self.volts = np.zeros_like(self.volts)
        return True


def run_program_simulated(model: BenchModel, truth: Truth, program: Program, seed: int = 0) -> tuple[Log, Outcome]:
    """Play ``program`` as ``laminate run --program`` does on a board whose plant is ``truth``;
    the log (as ``log.csv`` holds it) and how the run ended (a safety stop included)."""
    from kinematics.bench.job import limits_of
    from kinematics.bench.tasks import make_source

    board = SimulatedBoard(model, VirtualPlant(truth, model.conditioning, np.random.default_rng(seed)))
    source = make_source(model, program, None, None)
    hw = model.hardware
    outcome = run_loop(board, model.names, model.conditioning, list(model.estimators), source, limits_of(model),
                       hw.sampling_interval_ms * 1e-3, hw.link_timeout_ms * 1e-3)
    return log_of(model.names, outcome.record), outcome


def off_plant(model: BenchModel, factor: float, shift_deg: float) -> PlantFile:
    """A plant the design does not know: every stiffness and damping value of every joint, and the
    pumps' pressure constant and motor damping, ``factor`` times the design's (the pumps' Table 2
    values), both limits of every joint moved by ``shift_deg``."""
    from kinematics.plant.pump import TABLE2_PUMP

    joints = {name: {"c_k0_nm_per_rad_psi": j.c_k0_nm_per_rad_psi * factor,
                     "c_k1_nm_per_rad_psi": j.c_k1_nm_per_rad_psi * factor,
                     "c_b0_nms_per_rad_psi": j.c_b0_nms_per_rad_psi * factor,
                     "c_b1_nms_per_rad_psi": j.c_b1_nms_per_rad_psi * factor,
                     "theta_min_deg": math.degrees(j.theta_min_rad) + shift_deg,
                     "theta_max_deg": math.degrees(j.theta_max_rad) + shift_deg}
              for name, j in zip(model.names, model.joints, strict=True)}
    pump = {"k_p_psi_per_nm": TABLE2_PUMP.k_p_psi_per_nm * factor, "b_m_nms_per_rad": TABLE2_PUMP.b_m_nms_per_rad * factor}
    return PlantFile.model_validate({"joints": joints, "pump": pump})
