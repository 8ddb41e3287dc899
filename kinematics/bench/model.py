"""What the bench knows about a design before it has measured anything: its joints' lumped
parameters as the simulators would use them, its chain, and its hardware section's signal chain."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from kinematics.bench.conditioning import Conditioning, conditioning_of
from kinematics.control.estimation import EstimatorParams, estimator_params_for
from kinematics.plant.chain_dynamics import ChainActuators
from kinematics.plant.pouch import JointParams
from kinematics.plant.pump import TABLE2_PUMP, PumpChannelParams
from kinematics.plant.sensors import DEFAULT_SENSORS, DualSensorParams
from kinematics.robot.chain import Chain, build_chain
from kinematics.sim.chain import chain_model, design_joint_params
from laminate.geometry import build_laminate
from laminate.hardware import Hardware
from laminate.spec import Design


def estimator_of(identified: object) -> EstimatorParams:
    """The joint's sensor lines (its ``identified.sensors``), else the simulator's default sensors'."""
    s = getattr(identified, "sensors", None) if identified is not None else None
    if s is None:
        return estimator_params_for(DEFAULT_SENSORS)
    return EstimatorParams(s.ct1_v_per_rad, s.ct2_v, s.cb1_v_per_rad, s.cb2_v, s.s_v0_v2, s.s_v1_v2)


def pump_of(identified: object) -> PumpChannelParams:
    """A pump-channel with the joint's identified DC gain (the mean of A_p's diagonal) and mode
    (``identified.pump``), keeping Table 2's electrical values and channel; else Table 2's.

    With R_m, L_m, K_t, K_v fixed, the mode fixes b_m / J_m (from 2 zeta w_n = R_m/L_m + b_m/J_m)
    and then J_m (from w_n^2 = (R_m b_m + K_t K_v)/(L_m J_m)); the gain fixes k_p. A mode these
    cannot give (a damping below what R_m/L_m alone gives) keeps Table 2's mode and fits the gain."""
    p = getattr(identified, "pump", None) if identified is not None else None
    if p is None:
        return TABLE2_PUMP
    base = TABLE2_PUMP
    gain = 0.5 * (p.a_p_psi_per_v[0][0] + p.a_p_psi_per_v[1][1])
    b, j = base.b_m_nms_per_rad, base.J_m_kg_m2
    if p.natural_frequency_rad_s is not None and p.damping_ratio is not None:
        zero = 2.0 * p.damping_ratio * p.natural_frequency_rad_s - base.R_m_ohm / base.L_m_h
        denominator = p.natural_frequency_rad_s**2 * base.L_m_h - base.R_m_ohm * zero
        if zero > 0 and denominator > 0:
            j = base.K_t_nm_per_a * base.K_v_v_s_per_rad / denominator
            b = zero * j
    k_p = gain * (base.R_m_ohm * b + base.K_t_nm_per_a * base.K_v_v_s_per_rad) / (base.K_t_nm_per_a * b)
    return replace(base, b_m_nms_per_rad=b, J_m_kg_m2=j, k_p_psi_per_nm=k_p)


def sensors_of(identified: object) -> DualSensorParams:
    """Sensors whose lines in extension are the joint's ``identified.sensors`` (their compression
    slopes, noise and hysteresis the simulator's defaults: the identified block holds only what
    the estimator reads); else the simulator's default sensors."""
    s = getattr(identified, "sensors", None) if identified is not None else None
    if s is None:
        return DEFAULT_SENSORS
    top = replace(DEFAULT_SENSORS.top, slope_extension_v_per_rad=-s.ct1_v_per_rad, offset_v=s.ct2_v)
    bottom = replace(DEFAULT_SENSORS.bottom, slope_extension_v_per_rad=s.cb1_v_per_rad, offset_v=s.cb2_v)
    return DualSensorParams(top, bottom)


@dataclass(frozen=True)
class BenchModel:
    design: Design
    hardware: Hardware
    names: tuple[str, ...]
    """the joints in the chain's order"""
    joints: tuple[JointParams, ...]
    """the design's values: identified, else the pouch geometry's; inertia about each axis"""
    chain: Chain
    actuators: ChainActuators
    conditioning: Conditioning
    sensors: tuple[DualSensorParams, ...]
    """the design's sensors (:func:`sensors_of`)"""
    estimators: tuple[EstimatorParams, ...]
    """each joint's sensor lines and variances, as its estimator reads them"""
    pumps: tuple[PumpChannelParams, ...]
    """each joint's pump-channel (:func:`pump_of`)"""

    @property
    def single(self) -> bool:
        """A one-joint design: simulated by the single-joint model (no gravity, its inertia)."""
        return len(self.names) == 1


def bench_model(design: Design) -> BenchModel:
    """The bench model of ``design``. Raises DesignError when it has no ``hardware:`` section."""
    if design.hardware is None:
        raise design.error("this command needs the design's hardware: section (board, wiring per joint); see the README's Bench")
    laminate = build_laminate(design)
    chain = build_chain(laminate)
    actuators = chain_model(laminate, chain).actuators
    names = tuple(chain.joint_names)
    if len(names) == 1:
        joints: tuple[JointParams, ...] = (design_joint_params(design),)
    else:
        inertia = np.diag(pin.crba(chain.model, chain.model.createData(), chain.neutral()))
        joints = tuple(
            JointParams(float(actuators.c_k0_nm_per_rad_psi[i]), float(actuators.c_k1_nm_per_rad_psi[i]),
                        float(actuators.c_b0_nms_per_rad_psi[i]), float(actuators.c_b1_nms_per_rad_psi[i]),
                        float(actuators.theta_min_rad[i]), float(actuators.theta_max_rad[i]), float(inertia[i]))
            for i in range(len(names)))
    actuators = replace(actuators, theta_min_rad=np.array([j.theta_min_rad for j in joints]),
                        theta_max_rad=np.array([j.theta_max_rad for j in joints]))
    by_name = {j.name: j for j in design.joints}
    identified = [by_name[n].identified for n in names]
    return BenchModel(design, design.hardware, names, joints, chain, actuators, conditioning_of(design.hardware, list(names)),
                      tuple(sensors_of(i) for i in identified), tuple(estimator_of(i) for i in identified),
                      tuple(pump_of(i) for i in identified))
