"""A design's joints as the simulators and the bench model them: the one place where a joint's
``identified:`` block (:mod:`laminate.design.identified`) becomes simulator parameters. ``laminate
simulate`` (single joint and chain), ``laminate emulate`` and ``laminate run`` all read it here.

Per joint, each value from the block where it gives one, else the fallback:

- ``c_k``, ``c_b``, the angle limits: ``c_k0_nm_per_rad_psi`` ... ``theta_max_deg``, else the pouch
  geometry and Table 2's damping (:func:`laminate.joint_physics.lumped_parameters`);
- the two pump-channels (top, bottom): ``pump`` (:func:`pumps_of`), else Table 2's pump; each
  channel's ``R_f`` and ``C_f`` from the layout (:mod:`laminate.pneumatics.flow`), or Table 2's for a
  joint with an ``identified:`` block without ``pump``, the thesis's identified case (:func:`joint_pumps`);
- the simulated sensors: ``sensors`` (:func:`sensors_of`), else :data:`DEFAULT_SENSORS`;
- the estimator's lines and variances: ``sensors`` (:func:`estimator_of`), else matched to the
  default sensors;
- the inertia about the axis: ``inertia_kg_m2``, else the layers'. The single-joint model takes it
  as its ``J``; a chain carries what it adds to the layers as the joint's armature
  (:func:`with_identified_inertia`).

``sources`` say which: ``identified``, ``geometry``, ``default`` or ``layers``. Pressures psi.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pinocchio as pin

from kinematics.control.estimation import EstimatorParams, estimator_params_for
from kinematics.plant.chain_dynamics import ChainActuators
from kinematics.plant.constants import PASSIVE_DAMPING_NMS_PER_RAD, PASSIVE_STIFFNESS_NM_PER_RAD
from kinematics.plant.constants import with_identified_inertia as with_identified_inertia
from kinematics.plant.pouch import JointParams, joint_params_from_spec
from kinematics.plant.pump import TABLE2_PUMP, PumpChannelParams, sustained_pressure_psi
from kinematics.plant.sensors import DEFAULT_SENSORS, DualSensorParams, SensorParams
from kinematics.robot.chain import Chain, build_chain
from kinematics.sim.joint_tasks import Plant
from kinematics.sim.placement import ChainStrength
from laminate.design.spec import Design
from laminate.joint_physics import lumped_parameters
from laminate.layout.layers.paths import Laminate
from laminate.pneumatics.flow import PouchChannel, pouch_channels
from laminate.whatif.laid_out import laid_out

PumpPair = tuple[PumpChannelParams, PumpChannelParams]
"""a joint's (top, bottom) pump-channels"""

# Default desired stiffness of a chain's joints: this fraction of the most the weaker pouch gives at
# its pumps' largest sustained pressure, which leaves (22)-(23) room to reach either limit.
DEFAULT_STIFFNESS_FRACTION = 0.6
# The identified block holds each sensor's line in extension only; its compression slope keeps the
# default sensors' ratio to it (**assumption**, thesis 3.1: "more sensitive to deformation by
# extension"), so a sensor read through a larger amplifier gain is steeper both ways.
COMPRESSION_TO_EXTENSION = DEFAULT_SENSORS.top.slope_compression_v_per_rad / DEFAULT_SENSORS.top.slope_extension_v_per_rad


def _block(identified: Any, name: str) -> Any:
    return getattr(identified, name, None) if identified is not None else None


def pump_channel(gain_psi_per_v: float, natural_frequency_rad_s: float | None = None,
                 damping_ratio: float | None = None, base: PumpChannelParams = TABLE2_PUMP) -> PumpChannelParams:
    """A pump-channel with DC gain ``gain_psi_per_v`` and, where given, the pump's mode, keeping
    ``base``'s electrical values and channel.

    With R_m, L_m, K_t, K_v fixed, the mode fixes b_m / J_m (from 2 zeta w_n = R_m/L_m + b_m/J_m)
    and then J_m (from w_n^2 = (R_m b_m + K_t K_v)/(L_m J_m)); the gain fixes k_p. A mode these
    cannot give (a damping below what R_m/L_m alone gives) keeps ``base``'s mode and fits the gain."""
    b, j = base.b_m_nms_per_rad, base.J_m_kg_m2
    if natural_frequency_rad_s is not None and damping_ratio is not None:
        zero = 2.0 * damping_ratio * natural_frequency_rad_s - base.R_m_ohm / base.L_m_h
        denominator = natural_frequency_rad_s**2 * base.L_m_h - base.R_m_ohm * zero
        if zero > 0 and denominator > 0:
            j = base.K_t_nm_per_a * base.K_v_v_s_per_rad / denominator
            b = zero * j
    k_p = gain_psi_per_v * (base.R_m_ohm * b + base.K_t_nm_per_a * base.K_v_v_s_per_rad) / (base.K_t_nm_per_a * b)
    return replace(base, b_m_nms_per_rad=b, J_m_kg_m2=j, k_p_psi_per_nm=k_p)


def pumps_of(identified: Any) -> PumpPair:
    """The joint's (top, bottom) pump-channels: from ``identified.pump`` each with its own
    diagonal entry of A_p as DC gain and the identified mode (:func:`pump_channel`); else Table 2's.
    The channels are independent (thesis 5.3): A_p's off-diagonal coupling is not modelled."""
    p = _block(identified, "pump")
    if p is None:
        return (TABLE2_PUMP, TABLE2_PUMP)
    (a00, _), (_, a11) = p.a_p_psi_per_v
    top = pump_channel(a00, p.natural_frequency_rad_s, p.damping_ratio)
    return (top, top if a11 == a00 else pump_channel(a11, p.natural_frequency_rad_s, p.damping_ratio))


def with_channel(pump: PumpChannelParams, channel: PouchChannel) -> PumpChannelParams:
    """``pump`` feeding ``channel``: its ``R_f`` and ``C_f`` from the layout."""
    return replace(pump, R_f_ns_per_m5=channel.resistance_ns_per_m5, C_f_m5_per_n=channel.compliance_m5_per_n)


def joint_pumps(channels: dict[tuple[str, str], PouchChannel], name: str, identified: Any) -> tuple[PumpPair, str]:
    """The joint's (top, bottom) pump-channels and where their channels come from: a joint with an
    ``identified:`` block but no ``pump`` in it is the thesis's identified case, Table 2's pump and
    channel (``identified``); any other gets its channels' ``R_f`` and ``C_f`` from the layout
    (``geometry``), under the identified pump's map and mode where the block has them (``laminate
    identify`` fits the pump's mode apart from the channel's lag, docs/model.md §8, and writes no
    channel value: the layout's stay)."""
    pumps = pumps_of(identified)
    if identified is not None and _block(identified, "pump") is None:
        return pumps, "identified"
    return (with_channel(pumps[0], channels[(name, "top")]), with_channel(pumps[1], channels[(name, "bottom")])), "geometry"


def _identified_sensor(base: SensorParams, slope_v_per_rad: float, offset_v: float, variance_v2: float) -> SensorParams:
    """``base`` with the identified line and a total variance (noise plus the play operator's
    hysteresis, :func:`kinematics.plant.sensors.measurement_variances`) equal to the identified one:
    the noise takes what the hysteresis leaves; a variance below the hysteresis' alone narrows it."""
    hysteresis_v2 = (slope_v_per_rad * base.hysteresis_rad) ** 2 / 3.0
    hysteresis = base.hysteresis_rad if variance_v2 >= hysteresis_v2 else math.sqrt(3.0 * variance_v2) / slope_v_per_rad
    noise = math.sqrt(max(variance_v2 - hysteresis_v2, 0.0))
    return replace(base, slope_extension_v_per_rad=slope_v_per_rad, slope_compression_v_per_rad=COMPRESSION_TO_EXTENSION
                   * slope_v_per_rad, offset_v=offset_v, noise_std_v=noise, hysteresis_rad=hysteresis)


def sensors_of(identified: Any) -> DualSensorParams:
    """Simulated sensors whose lines in extension and variances are ``identified.sensors``
    (compression slopes :data:`COMPRESSION_TO_EXTENSION` of them); else the default sensors."""
    s = _block(identified, "sensors")
    if s is None:
        return DEFAULT_SENSORS
    return DualSensorParams(_identified_sensor(DEFAULT_SENSORS.top, -s.ct1_v_per_rad, s.ct2_v, s.s_v0_v2),
                            _identified_sensor(DEFAULT_SENSORS.bottom, s.cb1_v_per_rad, s.cb2_v, s.s_v1_v2))


def estimator_of(identified: Any) -> EstimatorParams:
    """The joint's sensor lines and variances (``identified.sensors``), else the default sensors'."""
    s = _block(identified, "sensors")
    if s is None:
        return estimator_params_for(DEFAULT_SENSORS)
    return EstimatorParams(s.ct1_v_per_rad, s.ct2_v, s.cb1_v_per_rad, s.cb2_v, s.s_v0_v2, s.s_v1_v2)


@dataclass(frozen=True)
class ChainModel:
    """Everything physical about a chain that the simulator needs, with where it came from."""

    chain: Chain
    """with each joint's identified inertia (:func:`with_identified_inertia`)"""
    actuators: ChainActuators
    pumps: tuple[PumpPair, ...]
    sensors: tuple[DualSensorParams, ...]
    estimators: tuple[EstimatorParams, ...]
    sources: dict[str, dict[str, str]]
    sensed: tuple[bool, ...] = ()
    """per joint, whether it carries angle sensors (``sensor.faces``); () for all: a joint without
    any is run open loop on its angle (:func:`kinematics.sim.chain.simulate_chain`)"""

    def unsensed(self) -> np.ndarray:
        """Mask of the joints without angle sensors."""
        return np.array([not s for s in self.sensed] if self.sensed else [False] * self.chain.nq, dtype=bool)

    @property
    def p_max_psi(self) -> np.ndarray:
        """Each joint's largest sustained pouch pressure, psi: its weaker pump-channel's DC gain at
        12 V (:func:`kinematics.plant.pump.sustained_pressure_psi`; 2.4 psi for Table 2's)."""
        return np.array([sustained_pressure_psi(p) for p in self.pumps])

    def default_stiffness(self) -> np.ndarray:
        """N m/rad per joint; see :data:`DEFAULT_STIFFNESS_FRACTION`."""
        weaker = np.minimum(self.actuators.c_k0_nm_per_rad_psi, self.actuators.c_k1_nm_per_rad_psi)
        return DEFAULT_STIFFNESS_FRACTION * weaker * self.p_max_psi

    def strength(self, gravity_m_s2: np.ndarray) -> ChainStrength:
        """What the pouches can do against the chain's weight under ``gravity_m_s2``."""
        model = self.chain.model.copy()
        model.gravity.linear = np.asarray(gravity_m_s2, dtype=float)
        return ChainStrength(model, self.actuators, self.p_max_psi)


def thesis_channels(model: ChainModel) -> ChainModel:
    """``model`` with every pump-channel's ``R_f`` and ``C_f`` Table 2's: the thesis's identified
    channel (0.8 ms) in place of the layout's, to compare a design with the plant the controllers
    were first tuned on."""
    table2 = lambda p: replace(p, R_f_ns_per_m5=TABLE2_PUMP.R_f_ns_per_m5, C_f_m5_per_n=TABLE2_PUMP.C_f_m5_per_n)  # noqa: E731
    sources = {name: {**s, "R_f": "Table 2", "C_f": "Table 2"} for name, s in model.sources.items()}
    return replace(model, pumps=tuple((table2(top), table2(bottom)) for top, bottom in model.pumps), sources=sources)


def _actuators(laminate: Laminate, chain: Chain) -> tuple[ChainActuators, dict[str, dict[str, str]]]:
    """Each joint's lumped parameters (identified, else pouch geometry) as arrays, and their sources."""
    design = laminate.design
    lumped = [lumped_parameters(design, laminate.linkage.joint(name).spec) for name in chain.joint_names]
    a = lambda f: np.array([f(p) for p in lumped], dtype=float)  # noqa: E731
    n = len(lumped)
    actuators = ChainActuators(
        c_k0_nm_per_rad_psi=a(lambda p: p.c_k0_nm_per_rad_psi),
        c_k1_nm_per_rad_psi=a(lambda p: p.c_k1_nm_per_rad_psi),
        c_b0_nms_per_rad_psi=a(lambda p: p.c_b0_nms_per_rad_psi),
        c_b1_nms_per_rad_psi=a(lambda p: p.c_b1_nms_per_rad_psi),
        theta_min_rad=chain.lower_rad,
        theta_max_rad=chain.upper_rad,
        passive_k_nm_per_rad=np.full(n, PASSIVE_STIFFNESS_NM_PER_RAD),
        passive_b_nms_per_rad=np.full(n, PASSIVE_DAMPING_NMS_PER_RAD),
    )
    return actuators, {name: dict(p.sources) for name, p in zip(chain.joint_names, lumped, strict=True)}


def chain_model(laminate: Laminate, chain: Chain) -> ChainModel:
    """Every joint of ``chain`` (built from ``laminate``) as the chain simulator runs it: the
    module docstring's values and their sources."""
    actuators, sources = _actuators(laminate, chain)
    identified = [laminate.linkage.joint(name).spec.identified for name in chain.joint_names]
    given = {i: float(ident.inertia_kg_m2) for i, ident in enumerate(identified)
             if ident is not None and ident.inertia_kg_m2 is not None}
    chain, inertia_sources = with_identified_inertia(chain, given)
    channels = pouch_channels(laminate)
    pumps = []
    for i, (name, ident) in enumerate(zip(chain.joint_names, identified, strict=True)):
        pair, sources[name]["R_f"] = joint_pumps(channels, name, ident)
        sources[name]["C_f"] = sources[name]["R_f"]
        pumps.append(pair)
        sources[name]["pump"] = "identified" if _block(ident, "pump") is not None else "default"
        sources[name]["sensors"] = "identified" if _block(ident, "sensors") is not None else "default"
        sources[name]["inertia_kg_m2"] = inertia_sources.get(i, "layers")
    design = laminate.design
    sensed = tuple(bool(design.sensor_of(laminate.linkage.joint(name).spec).faces) for name in chain.joint_names)
    for name, has in zip(chain.joint_names, sensed, strict=True):
        sources[name]["sensors"] = sources[name]["sensors"] if has else "none (sensor faces: []): open loop on the angle"
    return ChainModel(chain, actuators, tuple(pumps), tuple(sensors_of(i) for i in identified),
                      tuple(estimator_of(i) for i in identified), sources, sensed)


def single_joint_defaults(laminate: Laminate) -> JointParams:
    """What the design's geometry says about its one joint, for the single-joint simulator to
    fall back on where the joint has no identified values: c_k and the angle limits from the
    pouch model (:mod:`laminate.joint_physics`), damping from its default, and the driven link's
    inertia about the axis from the chain's real layers."""
    chain = build_chain(laminate)
    a, all_sources = _actuators(laminate, chain)
    inertia = float(pin.crba(chain.model, chain.model.createData(), chain.neutral())[0, 0])
    given = all_sources[chain.joint_names[0]]
    source = {"geometry": "pouch geometry (laminate.joint_physics)", "default": "default (Table 2 damping)",
              "identified": "design identified"}
    sources = {symbol: source[given[key]] for symbol, key in (
        ("c_k0", "c_k0_nm_per_rad_psi"), ("c_k1", "c_k1_nm_per_rad_psi"), ("c_b0", "c_b0_nms_per_rad_psi"),
        ("c_b1", "c_b1_nms_per_rad_psi"), ("theta_min", "theta_min_rad"), ("theta_max", "theta_max_rad"))}
    sources["J_pm"] = "link inertia about the joint axis from the layers (kinematics.robot.inertia)"
    return JointParams(float(a.c_k0_nm_per_rad_psi[0]), float(a.c_k1_nm_per_rad_psi[0]), float(a.c_b0_nms_per_rad_psi[0]),
                       float(a.c_b1_nms_per_rad_psi[0]), float(a.theta_min_rad[0]), float(a.theta_max_rad[0]), inertia,
                       sources=sources)


def design_joint_params(design: Design) -> JointParams:
    """The single-joint simulator's parameters for a one-joint design: its identified values,
    and the geometry's (:func:`single_joint_defaults`) for the rest. Raises DesignError."""
    return joint_params_from_spec(design.joints[0], single_joint_defaults(laid_out(design)))


# The docs/model.md symbols an identified block sets: the pump's, and the sensors' by what sets them.
_PUMP_SYMBOLS = ("J_m", "b_m", "k_p", "A_p", "pump_natural_frequency", "pump_damping_ratio")
_SENSOR_SOURCES = {
    "ct1": "ct1_v_per_rad", "ct2": "ct2_v", "cb1": "cb1_v_per_rad", "cb2": "cb2_v", "S_V0": "s_v0_v2", "S_V1": "s_v1_v2",
    "sensor_noise_std_top": "s_v0_v2 less the hysteresis' share",
    "sensor_noise_std_bottom": "s_v1_v2 less the hysteresis' share",
    "sensor_compression_slope_top": "ct1_v_per_rad times the default sensors' compression ratio (assumption)",
    "sensor_compression_slope_bottom": "cb1_v_per_rad times the default sensors' compression ratio (assumption)",
}


def design_joint_plant(design: Design) -> Plant:
    """The single-joint simulator's plant for a one-joint design: :func:`design_joint_params`, the
    joint's pump-channels (:func:`joint_pumps`), sensors and estimator, and the sources of what its
    block and the layout set."""
    spec = design.joints[0]
    ident = spec.identified
    where = f"design: joint {spec.name!r} identified"
    sources: dict[str, str] = {}
    if _block(ident, "pump") is not None:
        sources.update(dict.fromkeys(_PUMP_SYMBOLS,
                                     f"{where}.pump (A_p diagonal and mode, Table 2's R_m, L_m, K_t, K_v)"))
    if _block(ident, "sensors") is not None:
        sources.update({symbol: f"{where}.sensors.{what}" for symbol, what in _SENSOR_SOURCES.items()})
    laminate = laid_out(design)
    channels = pouch_channels(laminate)
    pumps, channel_source = joint_pumps(channels, spec.name, ident)
    if channel_source == "geometry":
        sources.update(channel_sources(channels[(spec.name, "top")], channels[(spec.name, "bottom")]))
    else:
        sources.update(dict.fromkeys(("R_f", "C_f", "channel_time_constant"),
                                     f"Table 2: the identified case ({where} block present)"))
    params = joint_params_from_spec(spec, single_joint_defaults(laminate))
    sensed = bool(design.sensor_of(spec).faces)
    return Plant(params, pumps, sensors_of(ident), estimator_of(ident), sources, sensed)


def channel_sources(top: PouchChannel, bottom: PouchChannel) -> dict[str, str]:
    """What the layout says of a joint's two channels, by docs/model.md symbol."""
    def each(what: str) -> str:
        return "; ".join(f"{c.face} " + what.format(c=c) for c in (top, bottom))

    return {
        "R_f": "geometry (laminate.pneumatics): " + each(
            "{c.length_m:.4g} m channel, passage {c.passage_width_m:.3g} x {c.passage_height_m:.3g} m"),
        "C_f": "geometry (laminate.pneumatics): " + each(
            "{c.pouch_volume_m3:.3g} m^3 pouch + {c.channel_volume_m3:.3g} m^3 channel, isothermal at 1 atm"),
        "channel_time_constant": "geometry: R_f C_f",
    }
