"""A design's identified pump, sensors and inertia reach the simulators
(:mod:`kinematics.sim.design_plant`): ``simulate --json`` shows them and where they came from, the
runs move the way the values say, each joint of a chain has its own pumps, and Table 2's own values
written as identified reproduce the default run."""

from __future__ import annotations

import csv
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from design_examples import chain_data, control_chain_data, tree_data
from kinematics.plant.pump import TABLE2_PUMP, dc_gain_psi_per_v, modes
from kinematics.plant.sensors import DEFAULT_SENSORS, dominant_fit, measurement_variances
from kinematics.robot.chain import build_chain
from kinematics.sim.design_plant import pumps_of, sensors_of, with_identified_inertia
from laminate.app.cli import app
from laminate.app.design_edit import write_identified
from laminate.design.identified import Identified, IdentifiedPump, IdentifiedSensors
from laminate.design.spec import design_from_data, load_design
from laminate.layout.build import build_laminate

REPO = Path(__file__).resolve().parents[1]
SINGLE = REPO / "designs" / "single_joint.yaml"
ARM = REPO / "designs" / "manipulator_3dof.yaml"
runner = CliRunner()

# A pump three times as fast as Table 2's (0.63 Hz, damping 0.47) and better damped, and stronger.
FAST_PUMP = {"a_p_psi_per_v": [[0.25, 0.02], [0.02, 0.3]], "natural_frequency_rad_s": 12.0, "damping_ratio": 0.7}
SENSORS = {"ct1_v_per_rad": -3.0, "ct2_v": 0.7, "cb1_v_per_rad": 2.5, "cb2_v": 0.6, "s_v0_v2": 0.004, "s_v1_v2": 0.0036}
TABLE2_MODES = modes(TABLE2_PUMP)


def _identified_copy(tmp_path: Path, source: Path, values: dict) -> Path:
    """``source`` copied and patched the way ``laminate identify --write`` patches it."""
    path = tmp_path / source.name
    shutil.copy(source, path)
    write_identified(load_design(path), values)
    return path


def _simulate(path: Path, out: Path, *args: str) -> dict:
    res = runner.invoke(app, ["simulate", str(path), *args, "--json", "-o", str(out)])
    assert res.exit_code == 0, res.stderr
    return json.loads(res.stdout)


def _columns(out: Path) -> dict[str, np.ndarray]:
    with (out / "trajectory.csv").open() as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) if r[k] else math.nan for r in rows]) for k in rows[0]}


def _settling_s(t: np.ndarray, p: np.ndarray, band: float = 0.02) -> float:
    """When the pressure last leaves ``band`` of its final value."""
    outside = np.nonzero(np.abs(p - p[-1]) > band * abs(p[-1]))[0]
    return float(t[outside[-1] + 1]) if outside.size else 0.0


def test_identified_pump_and_sensors_reach_the_single_joint_simulator(tmp_path):
    path = _identified_copy(tmp_path, SINGLE, {"joint": {"pump": FAST_PUMP, "sensors": SENSORS}})
    args = ("--controller", "open-loop", "--voltage", "6,3", "--duration", "6")
    ours = _simulate(path, tmp_path / "ours", *args)
    shipped = _simulate(SINGLE, tmp_path / "shipped", *args)
    p, sources = ours["params"], ours["params"]["sources"]
    # each pump-channel's DC gain is its own diagonal entry of A_p; the mode is the identified one
    assert np.array(p["A_p"]) == pytest.approx(np.array([[0.25, 0.0], [0.0, 0.3]]), rel=1e-12)
    assert p["pump_natural_frequency"] == pytest.approx(12.0, rel=1e-9)
    assert p["pump_damping_ratio"] == pytest.approx(0.7, rel=1e-9)
    assert {k: p[k] for k in ("ct1", "ct2", "cb1", "cb2", "S_V0", "S_V1")} == pytest.approx(
        {"ct1": -3.0, "ct2": 0.7, "cb1": 2.5, "cb2": 0.6, "S_V0": 0.004, "S_V1": 0.0036}, rel=1e-12)
    for symbol in ("k_p", "A_p", "pump_natural_frequency"):
        assert "identified.pump" in sources[symbol]
    assert sources["ct1"] == "design: joint 'joint' identified.sensors.ct1_v_per_rad"
    assert sources["R_m"] == "Table 2" and "assumption" in shipped["params"]["sources"]["ct1"]
    assert ours["metrics"]["final_pressures_psi"] == pytest.approx([0.25 * 6, 0.3 * 3], abs=2e-3)
    # a block with the bench's pump fit keeps the layout's channel (identify writes no channel
    # value); the shipped block without one is the thesis's case, Table 2's channel
    assert sources["R_f"].startswith("geometry") and shipped["params"]["sources"]["R_f"].startswith("Table 2")
    # the better damped pump behind the slower film channel does not overshoot; Table 2's does
    mine, theirs = _columns(tmp_path / "ours"), _columns(tmp_path / "shipped")
    assert mine["joint_p_top_psi"].max() < 1.02 * mine["joint_p_top_psi"][-1]
    assert theirs["joint_p_top_psi"].max() > 1.2 * theirs["joint_p_top_psi"][-1]


def test_noisier_identified_sensors_give_a_worse_estimate(tmp_path):
    """The default sensors' own lines with four times their variance: the simulated sensors are
    twice as noisy, and the deterministic estimate (15) about twice as far off."""
    s_v0, s_v1 = measurement_variances(DEFAULT_SENSORS)
    ct1, ct2, cb1, cb2 = dominant_fit(DEFAULT_SENSORS)
    noisy = {"ct1_v_per_rad": ct1, "ct2_v": ct2, "cb1_v_per_rad": cb1, "cb2_v": cb2, "s_v0_v2": 4 * s_v0, "s_v1_v2": 4 * s_v1}
    path = _identified_copy(tmp_path, SINGLE, {"joint": {"sensors": noisy}})
    args = ("--task", "sine", "--duration", "4")
    ours, shipped = (_simulate(p, tmp_path / n, *args)["metrics"] for p, n in ((path, "ours"), (SINGLE, "shipped")))
    ratio = ours["rms_deterministic_estimate_error_rad"] / shipped["rms_deterministic_estimate_error_rad"]
    assert 1.6 < ratio < 2.5, ratio


def _without_identified_inertia(tmp_path: Path) -> Path:
    data = yaml.safe_load(SINGLE.read_text())
    del data["linkage"]["chain"]["links"][0]["joint"]["identified"]["inertia_kg_m2"]
    path = tmp_path / "layers.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_the_chain_simulator_honours_an_identified_inertia(tmp_path):
    """The shipped single joint identifies the thesis rig's 1e-3 kg m^2: the chain simulator's
    one-joint chain carries it (the layers alone give ~5e-7), its bank is designed for it, and the
    heavy link answers a step later. Its weight is the layers'."""
    args = ("--controller", "model-based", "--task", "step", "--step-angle", "30", "--duration", "3")
    heavy = _simulate(SINGLE, tmp_path / "heavy", *args)
    light = _simulate(_without_identified_inertia(tmp_path), tmp_path / "light", *args)
    joint = heavy["params"]["joints"]["joint"]
    assert joint["inertia_kg_m2"] == pytest.approx(1e-3, rel=1e-9) and joint["sources"]["inertia_kg_m2"] == "identified"
    assert heavy["gains"]["joints"]["joint"]["inertia_kg_m2"] == pytest.approx(1e-3, rel=1e-9)
    bare = light["params"]["joints"]["joint"]
    assert 1e-8 < bare["inertia_kg_m2"] < 1e-5 and bare["sources"]["inertia_kg_m2"] == "layers"
    assert heavy["params"]["link_masses_kg"] == light["params"]["link_masses_kg"]
    rise = []
    for out in (tmp_path / "heavy", tmp_path / "light"):
        c = _columns(out)
        rise.append(float(c["t_s"][np.argmax(c["joint_q_rad"] >= 0.5 * math.radians(30))]))
    assert rise[0] > 1.5 * rise[1], rise


def _pump(a00: float, a11: float, **mode: float) -> dict:
    return {"a_p_psi_per_v": [[a00, 0.0], [0.0, a11]], **mode}


def test_each_joint_of_a_chain_runs_its_own_pumps(tmp_path):
    """j1 keeps Table 2's pumps, j2 has fast strong ones, j3 Table 2's mode at other gains: open
    loop at the same voltages each joint reaches its own A_p V, the joints with the bench's pump
    fit keep their layout's channels, and the model-based bank designs each joint's pressure loops
    for its own pumps."""
    data = control_chain_data(3)
    links = data["linkage"]["chain"]["links"]
    links[0]["joint"]["identified"] = {}  # the identified case: Table 2's channel, as the others
    links[1]["joint"]["identified"] = {"pump": _pump(0.3, 0.15, natural_frequency_rad_s=12.0, damping_ratio=0.7)}
    links[2]["joint"]["identified"] = {"pump": _pump(0.1, 0.25)}
    path = tmp_path / "pumps.yaml"
    path.write_text(yaml.safe_dump(data))
    ours = _simulate(path, tmp_path / "open", "--controller", "open-loop", "--voltage", "6,3", "--duration", "8")
    final = ours["metrics"]["final_pressures_psi"]
    assert final["j1"] == pytest.approx([1.2, 0.6], abs=5e-3)
    assert final["j2"] == pytest.approx([1.8, 0.45], abs=5e-3)
    assert final["j3"] == pytest.approx([0.6, 0.75], abs=5e-3)
    joints = ours["params"]["joints"]
    assert [joints[j]["sources"]["pump"] for j in ("j1", "j2", "j3")] == ["default", "identified", "identified"]
    assert joints["j2"]["pump"]["top"]["natural_frequency_rad_s"] == pytest.approx(12.0, rel=1e-9)
    assert joints["j3"]["pump"]["bottom"]["dc_gain_psi_per_v"] == pytest.approx(0.25, rel=1e-12)
    assert [joints[j]["p_max_psi"] for j in ("j1", "j2", "j3")] == pytest.approx([2.4, 0.15 * 12, 0.1 * 12])
    # identify fits the pump's mode apart from the channel's lag and writes no channel value
    assert [joints[j]["sources"]["R_f"] for j in ("j1", "j2", "j3")] == ["identified", "geometry", "geometry"]
    gains = _simulate(path, tmp_path / "bank", "--task", "step", "--duration", "1")["gains"]["joints"]
    assert gains["j1"]["low_level"]["top"]["ff_v_per_psi"] == pytest.approx(5.0)
    assert gains["j2"]["low_level"]["top"]["ff_v_per_psi"] == pytest.approx(1 / 0.3)
    assert gains["j2"]["low_level"]["bottom"]["ff_v_per_psi"] == pytest.approx(1 / 0.15)
    j3 = gains["j3"]["pressure_loop"]  # the same mode: about the same crossover (its two channels'
    assert j3["top"]["kp_v_per_psi"] == pytest.approx(2.5 * j3["bottom"]["kp_v_per_psi"], rel=0.05)  # lengths differ)
    kp = {j: gains[j]["pressure_loop"]["top"]["kp_v_per_psi"] for j in ("j1", "j2")}
    assert kp["j2"] < 0.9 * kp["j1"]  # j2's pump gives more pressure per volt near the crossover


def _table2_as_identified(data: dict) -> dict:
    """Every joint of a chain design given Table 2's pump and the default sensors as identified."""
    s_v0, s_v1 = measurement_variances(DEFAULT_SENSORS)
    ct1, ct2, cb1, cb2 = dominant_fit(DEFAULT_SENSORS)
    for link in data["linkage"]["chain"]["links"]:
        link["joint"].setdefault("identified", {}).update({
            "pump": _pump(0.2, 0.2, natural_frequency_rad_s=TABLE2_MODES.pump_natural_frequency_rad_s,
                          damping_ratio=TABLE2_MODES.pump_damping_ratio),
            "sensors": {"ct1_v_per_rad": ct1, "ct2_v": ct2, "cb1_v_per_rad": cb1, "cb2_v": cb2,
                        "s_v0_v2": s_v0, "s_v1_v2": s_v1}})
    return data


def test_table2_values_written_as_identified_reproduce_the_default_run(tmp_path):
    """Against the shipped arm as it is: a block with the bench's pump fit keeps the layout's
    channels, as a joint without a block does (identify writes no channel value)."""
    path = tmp_path / "arm.yaml"
    path.write_text(yaml.safe_dump(_table2_as_identified(yaml.safe_load(ARM.read_text()))))
    args = ("--task", "circle", "--duration", "3")
    ours, shipped = _simulate(path, tmp_path / "ours", *args), _simulate(ARM, tmp_path / "shipped", *args)
    assert all(j["sources"]["R_f"] == "geometry" for j in ours["params"]["joints"].values())
    assert all(j["sources"]["pump"] == j["sources"]["sensors"] == "identified" for j in ours["params"]["joints"].values())
    assert all(j["sources"]["pump"] == j["sources"]["sensors"] == "default" for j in shipped["params"]["joints"].values())

    def numbers(x, at=""):
        if isinstance(x, dict):
            for k, v in x.items():
                yield from numbers(v, f"{at}.{k}")
        elif isinstance(x, list):
            for i, v in enumerate(x):
                yield from numbers(v, f"{at}[{i}]")
        elif isinstance(x, float):
            yield at, x

    theirs = dict(numbers(shipped["metrics"]))
    assert theirs.keys() == dict(numbers(ours["metrics"])).keys()
    for key, value in numbers(ours["metrics"]):
        assert value == pytest.approx(theirs[key], rel=1e-4, abs=1e-9), key  # round-off: the mode rebuilt to J_m, b_m


GENERATED = {"chain1": chain_data(1), "chain3": control_chain_data(3), "chain5": control_chain_data(5), "tree": tree_data()}


@pytest.mark.parametrize("name", sorted(GENERATED))
def test_identified_inertias_are_met_at_the_flat_configuration(name):
    """Every joint asked for three times the inertia its layers give about its axis gets it where
    that can be had (a leaf always can), the links keep their weight; half of it cannot be had and
    leaves the joint as the layers made it."""
    chain = build_chain(build_laminate(design_from_data(GENERATED[name])))
    data, q0 = chain.model.createData(), chain.neutral()
    layers = np.diag(pin.crba(chain.model, data, q0)).copy()
    heavy, sources = with_identified_inertia(chain, {i: 3.0 * layers[i] for i in range(chain.nq)})
    met = np.diag(pin.crba(heavy.model, heavy.model.createData(), q0))
    identified = [i for i, s in sources.items() if s == "identified"]
    assert chain.nq - 1 in identified  # the last joint in depth-first order drives a leaf
    assert met[identified] == pytest.approx(3.0 * layers[identified], rel=1e-9)
    q = np.random.default_rng(1).uniform(chain.lower_rad, chain.upper_rad)
    assert pin.computeGeneralizedGravity(heavy.model, heavy.model.createData(), q) == pytest.approx(
        pin.computeGeneralizedGravity(chain.model, data, q), rel=1e-12, abs=1e-15)
    light, sources = with_identified_inertia(chain, {0: 0.5 * layers[0]})
    assert sources[0].startswith("layers") and light is chain


@settings(max_examples=60, deadline=None)
@given(a00=st.floats(0.01, 10.0), a11=st.floats(0.01, 10.0), wn=st.floats(0.5, 300.0), zeta=st.floats(0.05, 3.0))
def test_identified_pumps_have_the_identified_gains_and_mode(a00, a11, wn, zeta):
    top, bottom = pumps_of(Identified(pump=IdentifiedPump(a_p_psi_per_v=((a00, 0.0), (0.0, a11)),
                                                          natural_frequency_rad_s=wn, damping_ratio=zeta)))
    assert (dc_gain_psi_per_v(top), dc_gain_psi_per_v(bottom)) == pytest.approx((a00, a11), rel=1e-9)
    # a mode Table 2's motor (R_m, L_m, K_t, K_v) can have is the identified one; else its own
    possible = 2 * zeta * wn > TABLE2_PUMP.R_m_ohm / TABLE2_PUMP.L_m_h and (
        wn**2 * TABLE2_PUMP.L_m_h > TABLE2_PUMP.R_m_ohm * (2 * zeta * wn - TABLE2_PUMP.R_m_ohm / TABLE2_PUMP.L_m_h))
    expected = (wn, zeta) if possible else (TABLE2_MODES.pump_natural_frequency_rad_s, TABLE2_MODES.pump_damping_ratio)
    for pump in (top, bottom):
        m = modes(pump)
        assert (m.pump_natural_frequency_rad_s, m.pump_damping_ratio) == pytest.approx(expected, rel=1e-9)


@settings(max_examples=60, deadline=None)
@given(ct1=st.floats(-100, -0.01), cb1=st.floats(0.01, 100), ct2=st.floats(-5, 5), cb2=st.floats(-5, 5),
       s_v0=st.floats(0, 1), s_v1=st.floats(0, 1))
def test_identified_sensors_are_simulated_with_their_lines_and_variances(ct1, cb1, ct2, cb2, s_v0, s_v1):
    block = IdentifiedSensors(ct1_v_per_rad=ct1, ct2_v=ct2, cb1_v_per_rad=cb1, cb2_v=cb2, s_v0_v2=s_v0, s_v1_v2=s_v1)
    sensors = sensors_of(Identified(sensors=block))
    assert dominant_fit(sensors) == pytest.approx((ct1, ct2, cb1, cb2), rel=1e-12)
    assert measurement_variances(sensors) == pytest.approx((s_v0, s_v1), rel=1e-9, abs=1e-15)
