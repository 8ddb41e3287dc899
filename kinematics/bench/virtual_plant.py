"""The plant behind the emulated board: the simulators' own kernels, stepped at 1 kHz.

What it simulates is what ``laminate simulate`` does for the design, with ``PLANT.yaml``'s
overrides: a one-joint design is the single-joint model of thesis ch. 2-5 (eq (4) by
:func:`kinematics.plant.pouch.exact_joint_step` at the period's mean pressures, the link's
identified inertia, no gravity); any other design is the whole chain by
:class:`kinematics.plant.chain_dynamics.ChainPlant` with gravity along the bench's
``gravity_direction``. Every pump-channel advances by its exact ZOH step
(:func:`kinematics.plant.pump.zoh_step`), every sensor by the play operator and eq (8)
(:mod:`kinematics.plant.sensors`). The analog inputs see the conditioned voltages; the ADC
quantises them (:mod:`kinematics.bench.conditioning`). Pressures in psi.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from kinematics.bench.conditioning import Conditioning
from kinematics.bench.plant_file import PlantFile, PumpTruth, SensorsTruth
from kinematics.plant.chain_dynamics import ChainActuators, ChainPlant, gravity_vector
from kinematics.plant.pouch import JointParams, exact_joint_step
from kinematics.plant.pump import PumpChannelParams, discretize, zoh_step
from kinematics.plant.sensors import DualSensorParams, play, sensor_voltages
from kinematics.robot.chain import Chain

if TYPE_CHECKING:
    from kinematics.bench.model import BenchModel

PLANT_DT_S = 1e-3  # the simulators' 1 kHz
# Noise of the ADC itself, counts rms (**assumption**: the AVR's +-2 LSB absolute accuracy is
# mostly offset and gain; half a count of conversion noise is typical of a quiet Mega).
ADC_NOISE_COUNTS = 0.5


@dataclass(frozen=True)
class Truth:
    """Everything physical the emulator simulates, per joint in the chain's order."""

    joint_names: tuple[str, ...]
    joints: tuple[JointParams, ...]
    pumps: tuple[tuple[PumpChannelParams, PumpChannelParams], ...]
    sensors: tuple[DualSensorParams, ...]
    chain: Chain | None
    """None: the single-joint model (a one-joint design)"""
    actuators: ChainActuators | None
    gravity_m_s2: tuple[float, float, float]


def _pump(base: PumpChannelParams, *patches: PumpTruth | None) -> PumpChannelParams:
    for patch in patches:
        if patch is not None:
            base = replace(base, **patch.model_dump(exclude_none=True))
    return base


def _sensors(base: DualSensorParams, *patches: SensorsTruth | None) -> DualSensorParams:
    for patch in patches:
        if patch is None:
            continue
        top = replace(base.top, **patch.top.model_dump(exclude_none=True)) if patch.top else base.top
        bottom = replace(base.bottom, **patch.bottom.model_dump(exclude_none=True)) if patch.bottom else base.bottom
        base = DualSensorParams(top, bottom)
    return base


_JOINT_KEYS = {  # PLANT.yaml key -> (JointParams field, scale to its unit)
    "c_k0_nm_per_rad_psi": ("c_k0_nm_per_rad_psi", 1.0), "c_k1_nm_per_rad_psi": ("c_k1_nm_per_rad_psi", 1.0),
    "c_b0_nms_per_rad_psi": ("c_b0_nms_per_rad_psi", 1.0), "c_b1_nms_per_rad_psi": ("c_b1_nms_per_rad_psi", 1.0),
    "theta_min_deg": ("theta_min_rad", math.pi / 180.0), "theta_max_deg": ("theta_max_rad", math.pi / 180.0),
    "inertia_kg_m2": ("inertia_kg_m2", 1.0),
}


def make_truth(names: tuple[str, ...], design_joints: tuple[JointParams, ...],
               design_pumps: tuple[tuple[PumpChannelParams, PumpChannelParams], ...],
               design_sensors: tuple[DualSensorParams, ...], chain: Chain | None, actuators: ChainActuators | None,
               gravity_direction: tuple[float, float, float], plant: PlantFile) -> Truth:
    """The design's joints, pumps and sensors (what it believes: identified values, else the
    geometry's and the simulator's defaults) with ``plant``'s overrides."""
    joints, pumps, sensors = [], [], []
    for name, joint, design_pump, design_sensor in zip(names, design_joints, design_pumps, design_sensors, strict=True):
        given = plant.joints.get(name)
        values = {}
        if given is not None:
            for key, value in given.model_dump(exclude_none=True, exclude={"pump", "sensors"}).items():
                field, scale = _JOINT_KEYS[key]
                values[field] = value * scale
        joints.append(replace(joint, **values))
        pumps.append(tuple(_pump(channel, plant.pump, given.pump if given else None) for channel in design_pump))
        sensors.append(_sensors(design_sensor, plant.sensors, given.sensors if given else None))
    if actuators is not None:
        arr = lambda f: np.array([getattr(j, f) for j in joints], dtype=float)  # noqa: E731
        actuators = replace(actuators, c_k0_nm_per_rad_psi=arr("c_k0_nm_per_rad_psi"),
                            c_k1_nm_per_rad_psi=arr("c_k1_nm_per_rad_psi"),
                            c_b0_nms_per_rad_psi=arr("c_b0_nms_per_rad_psi"), c_b1_nms_per_rad_psi=arr("c_b1_nms_per_rad_psi"),
                            theta_min_rad=arr("theta_min_rad"), theta_max_rad=arr("theta_max_rad"))
    g = tuple(float(x) for x in gravity_vector(chain is not None, gravity_direction))
    return Truth(names, tuple(joints), tuple(pumps), tuple(sensors), chain, actuators, g)  # type: ignore[arg-type]


class VirtualPlant:
    """The truth advanced in steps of :data:`PLANT_DT_S` under held pump voltages."""

    def __init__(self, truth: Truth, conditioning: Conditioning, rng: np.random.Generator) -> None:
        self.truth = truth
        self.conditioning = conditioning
        self.rng = rng
        n = len(truth.joints)
        self.n = n
        channels = [discretize(p, PLANT_DT_S) for pair in truth.pumps for p in pair]  # j0 top, j0 bottom, ...
        self._ad = [c.ad for c in channels]
        self._bd = [c.bd for c in channels]
        self.pump_state = np.zeros((2 * n, 3))  # motor torque N m, speed rad/s, pouch pressure psi
        self.q = np.zeros(n)
        self.v = np.zeros(n)
        self.play = np.zeros((n, 2))
        self._chain = (ChainPlant(truth.chain, truth.actuators, np.array(truth.gravity_m_s2))
                       if truth.chain is not None and truth.actuators is not None else None)
        self._sources = self._channel_map()

    def _channel_map(self) -> dict[int, tuple[str, int, int]]:
        out = {}
        for i, j in enumerate(self.conditioning.joints):
            out[j.angle[0]], out[j.angle[1]] = ("angle", i, 0), ("angle", i, 1)
            out[j.pressure[0]], out[j.pressure[1]] = ("pressure", i, 0), ("pressure", i, 1)
            if j.reference is not None:
                out[j.reference] = ("reference", i, 0)
        return out

    @property
    def pressure_psi(self) -> np.ndarray:
        """(n, 2) pouch pressures, psi."""
        return self.pump_state[:, 2].reshape(self.n, 2)

    def step(self, volts: np.ndarray) -> None:
        """Advance by one period at pump voltages ``volts`` ((n, 2), V)."""
        before = self.pressure_psi.copy()
        for c in range(2 * self.n):
            tau, w, p = self.pump_state[c]
            self.pump_state[c] = zoh_step(self._ad[c], self._bd[c], tau, w, p, float(volts[c // 2, c % 2]))
        after = self.pressure_psi
        if self._chain is not None:
            self.q, self.v = self._chain.step(self.q, self.v, after[:, 0].copy(), after[:, 1].copy(), PLANT_DT_S)
        else:
            j = self.truth.joints[0]
            p0, p1 = 0.5 * (before[0] + after[0])
            self.q[0], self.v[0] = exact_joint_step(self.q[0], self.v[0], j.c_k0_nm_per_rad_psi * p0, j.c_k1_nm_per_rad_psi * p1,
                                                    j.c_b0_nms_per_rad_psi * p0 + j.c_b1_nms_per_rad_psi * p1,
                                                    j.theta_min_rad, j.theta_max_rad, j.inertia_kg_m2, PLANT_DT_S, 0.0)
        for i, s in enumerate(self.truth.sensors):
            self.play[i, 0] = play(self.play[i, 0], self.q[i], s.top.hysteresis_rad)
            self.play[i, 1] = play(self.play[i, 1], self.q[i], s.bottom.hysteresis_rad)

    def pin_volts(self, channel: int) -> float:
        """The voltage on analog input ``channel`` now (with the sensors' noise), V; an input
        nothing is wired to reads 0 V."""
        source = self._sources.get(channel)
        if source is None:
            return 0.0
        kind, i, side = source
        if kind == "pressure":
            return self.conditioning.pressure_volts(float(self.pressure_psi[i, side]))
        if kind == "reference":
            return self.conditioning.reference_volts(i, float(self.q[i]))
        s = self.truth.sensors[i]
        t, b = s.top, s.bottom
        noise = self.rng.standard_normal() * (t.noise_std_v if side == 0 else b.noise_std_v)
        v0, v1 = sensor_voltages(self.play[i, 0], self.play[i, 1], t.offset_v, t.slope_extension_v_per_rad,
                                 t.slope_compression_v_per_rad, b.offset_v, b.slope_extension_v_per_rad,
                                 b.slope_compression_v_per_rad, noise, noise)
        return v0 if side == 0 else v1

    def read_adc(self, channel: int) -> int:
        """analogRead: the pin's voltage, converted by the 10-bit ADC with its own noise."""
        volts = self.pin_volts(channel) + self.rng.standard_normal() * ADC_NOISE_COUNTS * (
            self.conditioning.adc_reference_v / 1024.0)
        return self.conditioning.counts(volts)


def truth_of(model: BenchModel, plant: PlantFile) -> Truth:
    """What the emulator simulates for ``model`` (a :class:`kinematics.bench.model.BenchModel`):
    the single-joint model for a one-joint design, else the chain, with ``plant``'s overrides."""
    return make_truth(model.names, model.joints, model.pumps, model.sensors, None if model.single else model.chain,
                      None if model.single else model.actuators, model.hardware.gravity_direction, plant)
