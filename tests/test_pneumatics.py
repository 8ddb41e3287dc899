"""Each pouch's channel resistance and compliance come from the layout (laminate.pneumatics),
and a joint fed by a longer channel is a slower joint in the simulator."""

from __future__ import annotations

import copy
import math
import random

import numpy as np
import pytest

from conftest import DESIGNS, GEOMETRY_KEYS, laminate_for
from kinematics.plant.pump import TABLE2_PUMP
from kinematics.sim.design_plant import design_joint_plant
from kinematics.sim.joint_tasks import JointTask, run_joint_task
from laminate.design.spec import design_from_data
from laminate.design.yamlio import load_yaml
from laminate.layout.build import build_laminate
from laminate.pneumatics.flow import ATMOSPHERIC_PRESSURE_PA, duct_resistance_ns_per_m5, pouch_channels
from random_designs import random_design


def _single_joint(base_length_mm: float, identified: bool = False) -> dict:
    data = copy.deepcopy(load_yaml(DESIGNS / "single_joint.yaml")[0])
    data["name"] = f"single_{base_length_mm:g}"
    data["linkage"]["chain"]["base"]["length_mm"] = base_length_mm
    if not identified:
        del data["linkage"]["chain"]["links"][0]["joint"]["identified"]
    return data


def _rise_time_s(plant, face: int) -> float:
    """63 % rise time of the pouch pressure after a 12 V step on its pump, s."""
    volts = (12.0, 0.0) if face == 0 else (0.0, 12.0)
    run = run_joint_task(plant, JointTask(controller="open-loop", task="step", voltages_v=volts, duration_s=6.0)).run
    p = run.pressure_psi[:, face]
    return float(run.t_s[np.argmax(p >= (1.0 - math.exp(-1.0)) * p[-1])])


@pytest.mark.parametrize("key", GEOMETRY_KEYS)
def test_every_pouch_has_a_channel_whose_resistance_goes_with_its_routed_length(key):
    lam = laminate_for(key)
    channels = pouch_channels(lam)
    assert set(channels) == {(c.joint, c.face) for c in lam.channels}
    for c in lam.channels:
        pc = channels[(c.joint, c.face)]
        assert 0.0 < pc.length_m <= c.centreline.length * 1e-3
        interior = lam.layouts[c.joint].pouch_interior
        assert pc.pouch_volume_m3 == pytest.approx(interior.area * 1e-6 * c_length(lam, c.joint) / math.pi, rel=1e-9)
        assert pc.compliance_m5_per_n == pytest.approx((pc.pouch_volume_m3 + pc.channel_volume_m3) / ATMOSPHERIC_PRESSURE_PA)
        # the same passage everywhere in one design: R / L is one number
        first = next(iter(channels.values()))
        assert pc.resistance_ns_per_m5 / pc.length_m == pytest.approx(first.resistance_ns_per_m5 / first.length_m, rel=1e-9)


def c_length(lam, joint: str) -> float:
    return lam.linkage.joint(joint).spec.pouch.length_mm * 1e-3


def test_generated_designs_give_positive_finite_channels():
    for seed in range(4):
        design = random_design(random.Random(seed))
        for pc in pouch_channels(build_laminate(design)).values():
            assert math.isfinite(pc.time_constant_s) and pc.time_constant_s > 0.0
            assert pc.passage_height_m <= pc.passage_width_m


def test_the_duct_formula_is_hagen_poiseuille_with_the_aspect_correction():
    mu, length, w, h = 1.81e-5, 0.05, 0.6e-3, 45e-6
    assert duct_resistance_ns_per_m5(length, w, h, mu) == pytest.approx(12 * mu * length / (w * h**3 * (1 - 0.63 * h / w)))
    assert duct_resistance_ns_per_m5(2 * length, w, h) == pytest.approx(2 * duct_resistance_ns_per_m5(length, w, h))
    with pytest.raises(ValueError):
        duct_resistance_ns_per_m5(length, w, 2 * w)


def test_a_much_longer_channel_is_a_slower_joint():
    short = design_from_data(_single_joint(40.0), "<short>")
    long = design_from_data(_single_joint(160.0), "<long>")
    ch_short = pouch_channels(build_laminate(short))[("joint", "top")]
    ch_long = pouch_channels(build_laminate(long))[("joint", "top")]
    assert ch_long.length_m > 2.0 * ch_short.length_m
    assert ch_long.resistance_ns_per_m5 / ch_short.resistance_ns_per_m5 == pytest.approx(
        ch_long.length_m / ch_short.length_m, rel=1e-9)
    plant_short, plant_long = design_joint_plant(short), design_joint_plant(long)
    assert plant_long.pumps[0].R_f_ns_per_m5 == pytest.approx(ch_long.resistance_ns_per_m5)
    assert plant_short.sources["R_f"].startswith("geometry")
    assert _rise_time_s(plant_long, 0) > 1.5 * _rise_time_s(plant_short, 0)


def test_a_joint_with_identified_values_keeps_table_2s_channel():
    design = design_from_data(_single_joint(160.0, identified=True), "<identified>")
    plant = design_joint_plant(design)
    for pump in plant.pumps:
        assert (pump.R_f_ns_per_m5, pump.C_f_m5_per_n) == (TABLE2_PUMP.R_f_ns_per_m5, TABLE2_PUMP.C_f_m5_per_n)
    assert "Table 2" in plant.sources["R_f"]
