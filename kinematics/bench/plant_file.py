"""``PLANT.yaml``: the truth ``laminate emulate`` simulates, where it differs from the design.

Per joint the keys of a joint's ``identified:`` block (``c_k0_nm_per_rad_psi``, ...,
``theta_max_deg``, ``inertia_kg_m2``); ``pump:`` (the pump-channel parameters of Table 2 by the
names of :class:`kinematics.plant.pump.PumpChannelParams`) and ``sensors:`` (``top:`` and
``bottom:`` by the names of :class:`kinematics.plant.sensors.SensorParams`), at the top level for
every joint or inside a joint for that one. Validated like the design: unknown keys and bad
values are errors naming the file, the field and the line.
"""

from __future__ import annotations

from pathlib import Path

from pydantic import Field, ValidationError

from laminate.design.errors import DesignError, Problem
from laminate.design.identified import IdentifiedJoint
from laminate.design.problems import validation_problems
from laminate.design.stack import Strict
from laminate.design.suggest import did_you_mean
from laminate.design.yamlio import load_yaml


class PumpTruth(Strict):
    """Table 2's pump-channel parameters; each one given replaces its Table 2 value."""

    R_m_ohm: float | None = Field(default=None, gt=0)
    L_m_h: float | None = Field(default=None, gt=0)
    J_m_kg_m2: float | None = Field(default=None, gt=0)
    K_t_nm_per_a: float | None = Field(default=None, gt=0)
    K_v_v_s_per_rad: float | None = Field(default=None, ge=0)
    b_m_nms_per_rad: float | None = Field(default=None, ge=0)
    R_f_ns_per_m5: float | None = Field(default=None, gt=0)
    C_f_m5_per_n: float | None = Field(default=None, gt=0)
    k_p_psi_per_nm: float | None = Field(default=None, gt=0)


class SensorTruth(Strict):
    """One liquid-metal sensor's conditioned output (V, rad)."""

    slope_extension_v_per_rad: float | None = Field(default=None, gt=0, le=100)
    slope_compression_v_per_rad: float | None = Field(default=None, ge=0, le=100)
    offset_v: float | None = Field(default=None, ge=0, le=50)
    noise_std_v: float | None = Field(default=None, ge=0, le=10)
    hysteresis_rad: float | None = Field(default=None, ge=0, le=1)


class SensorsTruth(Strict):
    top: SensorTruth | None = None
    bottom: SensorTruth | None = None


class PlantJoint(IdentifiedJoint):
    """One joint's truth: the identified keys, and this joint's own pump and sensors."""

    pump: PumpTruth | None = None
    sensors: SensorsTruth | None = None


class PlantFile(Strict):
    joints: dict[str, PlantJoint] = Field(default_factory=dict)
    pump: PumpTruth | None = None
    sensors: SensorsTruth | None = None


def load_plant(path: str | Path, joint_names: list[str]) -> PlantFile:
    """Read and validate ``PLANT.yaml`` against the design's joints. Raises DesignError."""
    data, lines = load_yaml(Path(path))
    file = str(path)
    if not isinstance(data, dict):
        raise DesignError(Problem("a plant file must be a mapping of keys to values", line=1), file)
    try:
        plant = PlantFile.model_validate(data)
    except ValidationError as err:
        raise DesignError(validation_problems(err, lines, PlantFile), file) from None
    unknown = [n for n in plant.joints if n not in joint_names]
    if unknown:
        problems = [Problem(f"no joint {n!r} in the design{did_you_mean(n, joint_names)}; "
                            f"its joints are {', '.join(joint_names)}", f"joints.{n}",
                            lines.get(("joints", n))) for n in unknown]
        raise DesignError(problems, file)
    return plant
