"""The lumped joint model (1)-(6), its inverses (14), (22)-(23), the pump map (7) and (17)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from kinematics.plant.pouch import (
    TABLE2_JOINT,
    THESIS_A_P_PSI_PER_V,
    JointParams,
    equilibrium_angle,
    equivalent_damping,
    equivalent_stiffness,
    feedforward_top_pressure,
    has_equilibrium,
    joint_acceleration,
    joint_params_from_spec,
    pump_map_pressure,
    pump_map_voltage,
    spring_torque,
    stiffness_angle_feedforward,
)
from laminate.design.spec import load_design

DESIGNS = Path(__file__).resolve().parents[1] / "designs"

# an asymmetric joint, so a formula that swaps c0/c1 or the limits cannot pass by symmetry
SKEWED = JointParams(c_k0_nm_per_rad_psi=0.3, c_k1_nm_per_rad_psi=0.8, c_b0_nms_per_rad_psi=2e-4,
                     c_b1_nms_per_rad_psi=5e-5, theta_min_rad=-1.2, theta_max_rad=0.7, inertia_kg_m2=2e-3)


def test_equilibrium_is_the_stiffness_weighted_rest_angle():
    # (1): k0 = 0.3 * 2 = 0.6 at theta_max, k1 = 0.8 * 1 = 0.8 at theta_min
    assert equilibrium_angle(SKEWED, 2.0, 1.0) == pytest.approx((0.6 * 0.7 + 0.8 * -1.2) / 1.4)
    assert equivalent_stiffness(SKEWED, 2.0, 1.0) == pytest.approx(1.4)
    assert equivalent_damping(SKEWED, 2.0, 1.0) == pytest.approx(2e-4 * 2 + 5e-5 * 1)
    # one pouch alone pulls the joint to that spring's rest angle
    assert equilibrium_angle(SKEWED, 1.0, 0.0) == pytest.approx(0.7)
    assert equilibrium_angle(SKEWED, 0.0, 1.0) == pytest.approx(-1.2)


def test_spring_torque_is_eq4_and_defined_at_zero_pressure():
    for p0, p1, th in [(1.0, 2.0, 0.3), (0.2, 0.0, -1.0), (1.5, 0.5, 0.0)]:
        k = equivalent_stiffness(SKEWED, p0, p1)
        assert spring_torque(SKEWED, th, p0, p1) == pytest.approx(-k * (th - equilibrium_angle(SKEWED, p0, p1)))
    assert spring_torque(SKEWED, 0.4, 0.0, 0.0) == 0.0
    assert not has_equilibrium(SKEWED, 0.0, 0.0)
    assert math.isfinite(equilibrium_angle(SKEWED, 0.0, 0.0))
    acc = joint_acceleration(SKEWED, 0.1, 2.0, 1.0, 1.0)
    expected = (spring_torque(SKEWED, 0.1, 1.0, 1.0) - equivalent_damping(SKEWED, 1.0, 1.0) * 2.0) / 2e-3
    assert acc == pytest.approx(expected)


@pytest.mark.parametrize("joint", [TABLE2_JOINT, SKEWED])
def test_feedforward_14_inverts_5(joint):
    for p1_star in (0.3, 1.0, 2.0):
        for th in np.linspace(joint.theta_min_rad + 0.05, joint.theta_max_rad - 0.05, 9):
            p0 = feedforward_top_pressure(joint, p1_star, th)
            assert p0 >= 0
            assert equilibrium_angle(joint, p0, p1_star) == pytest.approx(th, abs=1e-12)


@pytest.mark.parametrize("joint", [TABLE2_JOINT, SKEWED])
def test_feedforward_22_23_gives_theta_des_and_k_des_exactly(joint):
    for k_des in (0.25, 1.0, 3.0):
        for th in np.linspace(joint.theta_min_rad + 0.01, joint.theta_max_rad - 0.01, 11):
            p0, p1 = stiffness_angle_feedforward(joint, th, k_des)
            assert equilibrium_angle(joint, p0, p1) == pytest.approx(th, abs=1e-12)
            assert equivalent_stiffness(joint, p0, p1) == pytest.approx(k_des, rel=1e-12)


def test_step_target_pressures_match_hand_calculation():
    # Table 2 joint, limits +-pi/2, x_des = [pi/3, 1]: P0 = (5 pi/6)/(0.5 pi) = 5/3, P1 = (pi/6)/(0.5 pi) = 1/3
    p0, p1 = stiffness_angle_feedforward(TABLE2_JOINT, math.pi / 3, 1.0)
    assert (p0, p1) == pytest.approx((5 / 3, 1 / 3))


def test_17_inverts_7():
    rng = np.random.default_rng(3)
    for a in (np.array(THESIS_A_P_PSI_PER_V), np.diag([0.2, 0.2]), rng.uniform(0.05, 0.5, (2, 2)) + np.eye(2)):
        for _ in range(5):
            v = rng.uniform(0, 12, 2)
            assert pump_map_voltage(a, pump_map_pressure(a, v)) == pytest.approx(v, abs=1e-10)
    # (7) with the thesis map, by hand
    assert pump_map_pressure(THESIS_A_P_PSI_PER_V, [10.0, 5.0]) == pytest.approx([2.2, 2.4])


def test_joint_params_validate():
    with pytest.raises(ValueError):
        JointParams(theta_min_rad=0.5, theta_max_rad=0.5)
    with pytest.raises(ValueError):
        JointParams(c_k0_nm_per_rad_psi=0.0)


def test_joint_params_from_the_single_joint_design():
    design = load_design(DESIGNS / "single_joint.yaml")
    (joint,) = design.joints
    jp = joint_params_from_spec(joint)
    ident = joint.identified
    assert ident is not None
    assert jp.c_k0_nm_per_rad_psi == ident.c_k0_nm_per_rad_psi
    assert jp.inertia_kg_m2 == ident.inertia_kg_m2
    if ident.theta_max_deg is not None:
        assert jp.theta_max_rad == pytest.approx(math.radians(ident.theta_max_deg))
        assert jp.sources["theta_max"].startswith("design")
    assert jp.sources["c_k0"].startswith("design")


def test_joint_params_fall_back_to_table2_and_say_so(tmp_path):
    text = (DESIGNS / "single_joint.yaml").read_text()
    stripped = "\n".join(line for line in text.splitlines()
                         if not any(k in line for k in ("identified:", "_psi:", "_deg:", "inertia_kg_m2:")))
    path = tmp_path / "bare.yaml"
    path.write_text(stripped + "\n")
    (joint,) = load_design(path).joints
    assert joint.identified is None
    jp = joint_params_from_spec(joint)
    assert jp == TABLE2_JOINT
    assert all(src.startswith("default") for src in jp.sources.values())


def test_end_stop_acts_only_beyond_a_limit_and_outstiffens_the_pouches():
    from kinematics.plant.pouch import STOP_STIFFNESS_NM_PER_RAD, end_stop

    assert end_stop(SKEWED, 0.0, 1.0) == (0.0, 0.0, 0.0)
    assert end_stop(SKEWED, SKEWED.theta_max_rad, 1.0) == (0.0, 0.0, 0.0)  # resting on the limit
    k, b, rest = end_stop(SKEWED, SKEWED.theta_max_rad + 0.01, 2.4)
    assert rest == SKEWED.theta_max_rad and k >= 100 * 2.4 and b > 0
    k, _, rest = end_stop(SKEWED, SKEWED.theta_min_rad - 0.01, 0.0)  # empty pouches: the floor
    assert rest == SKEWED.theta_min_rad and k == STOP_STIFFNESS_NM_PER_RAD
    # in eq (4): 0.02 rad beyond theta_max the stop adds -k_stop * 0.02 to the pouch torque
    th = SKEWED.theta_max_rad + 0.02
    k_stop = end_stop(SKEWED, th, equivalent_stiffness(SKEWED, 1.0, 1.0))[0]
    extra = joint_acceleration(SKEWED, th, 0.0, 1.0, 1.0) * SKEWED.inertia_kg_m2 - spring_torque(SKEWED, th, 1.0, 1.0)
    assert extra == pytest.approx(-k_stop * 0.02) and k_stop == pytest.approx(100 * 1.1)


def test_chain_and_single_joint_share_the_end_stop():
    import kinematics.plant.chain_dynamics as cd
    import kinematics.plant.pouch as pm

    assert cd.STOP_STIFFNESS_NM_PER_RAD == pm.STOP_STIFFNESS_NM_PER_RAD
    assert cd.STOP_DAMPING_NMS_PER_RAD == pm.STOP_DAMPING_NMS_PER_RAD


def test_psi_to_pascal_is_defined_once():
    # kinematics works in psi; the one conversion constant lives in laminate.joint_physics
    root = Path(__file__).resolve().parents[1]
    defs = [f for d in ("kinematics", "laminate", "export", "bench") if (root / d).is_dir()
            for f in (root / d).rglob("*.py") if "PA_PER_PSI =" in f.read_text()]
    assert [f.relative_to(root).as_posix() for f in defs] == ["laminate/joint_physics/units.py"]
