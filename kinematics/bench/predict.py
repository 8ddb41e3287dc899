"""What the simulator predicts for a bench task: the same task, bank and loop period on the
design's own values (what it believes before the bench), without the link: the emulator's plant
(:mod:`kinematics.bench.virtual_plant`, the simulators' kernels) sensed at every sampling
interval, its exact sensor volts and pressures into the bank, the answers held over the period;
and the same with each answer held for the link's delay first (whole periods).

The delay: the board samples at the start of its analog burst, the frame completes on the host
after the burst, the host computes and its PWM messages cross the link."""

from __future__ import annotations

from typing import Any

import numpy as np

from kinematics.bench.model import BenchModel
from kinematics.bench.plant_file import PlantFile
from kinematics.bench.tasks import BenchTask, make_source, rms, tracking_window
from kinematics.bench.virtual_plant import PLANT_DT_S, VirtualPlant, truth_of
from kinematics.plant.pump import V_MAX_V


def link_delay_periods(timing: dict[str, Any]) -> int:
    """Whole loop periods between a sample and its answer's PWM, from a run's timing metrics."""
    wire = timing["wire_ms"]
    host = timing["host_latency_ms"]["median"] or 0.0
    delay_ms = wire["analog_burst"] + host + wire["pwm_messages"]
    return max(0, round(delay_ms / timing["sampling_interval_ms"]))


def simulate_task(model: BenchModel, task: BenchTask, duration_s: float, delay_periods: int, seed: int = 0) -> float:
    """RMS angle error (rad) of ``task`` on the design's values, answers ``delay_periods`` late."""
    truth = truth_of(model, PlantFile())
    plant = VirtualPlant(truth, model.conditioning, np.random.default_rng(seed))
    source = make_source(model, None, task, duration_s)
    period = model.hardware.sampling_interval_ms * 1e-3
    substeps = max(1, round(period / PLANT_DT_S))
    cap = min(model.hardware.supply_v, V_MAX_V)
    pending = [np.zeros((len(model.names), 2))] * delay_periods
    channels = [j.angle for j in model.conditioning.joints]
    rows = int(source.duration_s / period)
    t = np.arange(rows) * period
    error = np.empty((rows, len(model.names)))
    for k in range(rows):
        sensor_v = np.array([[plant.pin_volts(a), plant.pin_volts(b)] for a, b in channels])
        cmd = source(t[k], sensor_v, plant.pressure_psi.copy())
        error[k] = plant.q - cmd.theta_des_rad
        pending.append(np.clip(cmd.volts, 0.0, cap))
        volts = pending.pop(0)
        for _ in range(substeps):
            plant.step(volts)
    return rms(error[tracking_window(t, task)])


def predict(model: BenchModel, task: BenchTask, duration_s: float, delay_periods: int) -> dict[str, Any]:
    """The simulator's RMS angle error for ``task``, without and with the link's delay."""
    return {
        "rms_angle_error_rad": simulate_task(model, task, duration_s, 0),
        "rms_angle_error_rad_with_link_delay": simulate_task(model, task, duration_s, delay_periods),
        "link_delay_periods": delay_periods,
        "control_period_s": model.hardware.sampling_interval_ms * 1e-3,
        "plant": "the design's values (the emulator's plant without --plant), no link",
    }
