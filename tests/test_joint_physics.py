"""Joint physics from pouch geometry (docs/model.md §6): limits, torque, lumped parameters."""

from __future__ import annotations

import copy
import io
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image
from rich.console import Console
from scipy.integrate import quad
from typer.testing import CliRunner

from export.joints_plot import PANEL_SIZE_PX, pressure_colours, write_joints_png
from laminate.app.cli import app
from laminate.app.joint_report import joints_report, joints_table
from laminate.design.errors import DesignError
from laminate.design.spec import design_from_data, load_design
from laminate.design.stack import THESIS_LAYERS, Layer
from laminate.joint_physics import (
    DEFAULT_DAMPING_NMS_PER_RAD_PSI,
    FLAT_CLAMP_CONTRACTION,
    MAX_CONTRACTION,
    PA_PER_PSI,
    PouchGeometry,
    analyse_joint,
    angle_limits,
    blocked_torque_nm,
    half_angle_at,
    half_angle_for_ratio,
    joint_chord_m,
    lumped_parameters,
    moment_arm_m,
    pouch_chord_m,
    pouch_offsets_m,
    pouch_tension_n,
    pouch_torque_nm,
    pouch_volume_m3,
    volume_at_m3,
)

DESIGNS = Path(__file__).resolve().parents[1] / "designs"

MM = 1e-3
KPA = 1e3

MINIMAL: dict[str, Any] = {
    "name": "t",
    "linkage": {
        "chain": {
            "base": {"length_mm": 30, "width_mm": 20},
            "links": [
                {"name": "l1", "length_mm": 20,
                 "joint": {"name": "j1", "gap_mm": 1.0, "pouch": {"length_mm": 8, "width_mm": 8}}}
            ],
        }
    },
}


def design_with(joint_extra: dict | None = None, **top: object):
    data = copy.deepcopy(MINIMAL)
    data.update(top)
    if joint_extra:
        data["linkage"]["chain"]["links"][0]["joint"].update(joint_extra)
    return design_from_data(data)


def pouch(l_mm=8.0, w_mm=8.0, g_mm=1.0, h_mm=0.444, model="pin_hinge") -> PouchGeometry:
    return PouchGeometry(l_mm * MM, w_mm * MM, g_mm * MM, h_mm * MM, model)


MODELS = ("pin_hinge", "arc_flexure")


# --- the pouch ---------------------------------------------------------------------------------


def test_contraction_limit_is_one_minus_two_over_pi():
    l = 10 * MM
    assert 1 - pouch_chord_m(l, math.pi / 2) / l == pytest.approx(1 - 2 / math.pi, rel=1e-12)
    assert pytest.approx(0.3634, abs=1e-4) == MAX_CONTRACTION
    # a round pouch is a circle of perimeter 2 l: volume D * pi (l/pi)^2, an independent check
    assert pouch_volume_m3(l, 3 * MM, math.pi / 2) == pytest.approx(3 * MM * l**2 / math.pi, rel=1e-12)
    # chord falls monotonically from l (flat) to 2l/pi (round), and the inverse finds t back
    ts = np.linspace(0, math.pi / 2, 50)
    chords = [pouch_chord_m(l, t) for t in ts]
    assert chords[0] == pytest.approx(l) and all(np.diff(chords) < 0)
    for t in ts[1:]:
        assert half_angle_for_ratio(pouch_chord_m(l, t) / l) == pytest.approx(t, abs=1e-7)
    assert half_angle_for_ratio(0.5) == pytest.approx(math.pi / 2)  # cannot contract further


def test_tension_is_virtual_work_of_the_pouch():
    l, w, p = 9 * MM, 7 * MM, 30 * KPA
    for t in (0.1, 0.5, 1.0, 1.4):
        dt = 1e-6
        dv = pouch_volume_m3(l, w, t + dt) - pouch_volume_m3(l, w, t - dt)
        dl = pouch_chord_m(l, t + dt) - pouch_chord_m(l, t - dt)
        assert pouch_tension_n(p, l, w, t) == pytest.approx(-p * dv / dl, rel=1e-6)
    assert pouch_tension_n(p, l, w, math.pi / 2) == pytest.approx(0, abs=1e-9)
    assert math.isinf(pouch_tension_n(p, l, w, 0.0))


# --- joint kinematics against explicit constructions -------------------------------------------


def _rotate(point, angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([c * point[0] - s * point[1], s * point[0] + c * point[1]])


@pytest.mark.parametrize("phi", [0.05, 0.4, 1.0, 1.6, 2.5])
def test_pin_chord_matches_rotated_bond_points(phi):
    p = pouch(l_mm=8, h_mm=0.6)
    l, h = p.length_m, p.offset_m
    # hinge at the origin, pouch plane at +h; each link turns by phi/2 toward the pouch
    right = _rotate((l / 2, h), phi / 2)
    left = _rotate((-l / 2, h), -phi / 2)
    assert joint_chord_m(p, phi) == pytest.approx(np.linalg.norm(right - left), rel=1e-12)


@pytest.mark.parametrize("phi", [0.05, 0.4, 1.0, 1.6, 2.5])
def test_arc_chord_matches_bent_gap_construction(phi):
    p = pouch(l_mm=8, g_mm=2, h_mm=0.6, model="arc_flexure")
    l, g, h = p.length_m, p.gap_m, p.offset_m
    r = g / phi  # the gap bends into an arc of length g on the hinge plane, centre above it
    centre = np.array([0.0, r])
    ends = []
    for sign in (1, -1):
        edge = centre + r * np.array([sign * math.sin(phi / 2), -math.cos(phi / 2)])
        tangent = np.array([sign * math.cos(phi / 2), math.sin(phi / 2)])
        inward = (centre - edge) / r
        ends.append(edge + (l - g) / 2 * tangent + h * inward)
    assert joint_chord_m(p, phi) == pytest.approx(np.linalg.norm(ends[0] - ends[1]), rel=1e-10)


@pytest.mark.parametrize("model", MODELS)
def test_moment_arm_is_minus_chord_derivative_and_h_at_flat(model):
    p = pouch(l_mm=6, g_mm=1.5, h_mm=0.5, model=model)
    assert moment_arm_m(p, 0.0) == pytest.approx(p.offset_m, rel=1e-9)
    for phi in (0.01, 0.3, 1.2, 2.0):
        d = 1e-6
        numeric = -(joint_chord_m(p, phi + d) - joint_chord_m(p, phi - d)) / (2 * d)
        assert moment_arm_m(p, phi) == pytest.approx(numeric, rel=1e-6)


# --- angle limits ------------------------------------------------------------------------------


def test_zero_offset_stroke_limit_is_about_101_degrees():
    expected = 2 * math.acos(2 / math.pi)  # cos(phi/2) = 2/pi when h = 0
    stroke = angle_limits(pouch(h_mm=0.0)).stroke_rad
    assert stroke == pytest.approx(expected, abs=1e-9)
    assert math.degrees(stroke) == pytest.approx(100.9, abs=0.05)
    # a long pouch with an offset approaches it from below
    long = [math.degrees(angle_limits(pouch(l_mm=l, h_mm=0.444)).stroke_rad) for l in (10, 50, 250, 500)]
    assert all(np.diff(long) > 0) and long[-1] < math.degrees(expected) and long[-1] > 100.5


def _random_pouches(n: int, seed: int) -> list[PouchGeometry]:
    """Generated pouches: lengths 2-30 mm, gaps up to 90 % of the length, offsets 0-2 mm."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        l_mm = rng.uniform(2.0, 30.0)
        out.append(pouch(l_mm=l_mm, w_mm=rng.uniform(2, 20), g_mm=rng.uniform(0.05, 0.9) * l_mm,
                         h_mm=rng.uniform(0.0, 2.0), model=str(rng.choice(MODELS))))
    return out


def test_the_forward_model_agrees_with_scipy_optimize():
    """The model's own root finds and peak search (laminate.joint_physics.roots, no scipy at run
    time) against scipy.optimize's brentq and bounded minimisation."""
    from scipy.optimize import brentq, minimize_scalar

    from laminate.joint_physics import peak_torque_nm
    from laminate.joint_physics.limits import stroke_limit_rad
    from laminate.joint_physics.pouch import dsinc, sinc

    ratios = np.concatenate([1 - np.logspace(-10, -1, 40), np.linspace(2 / math.pi + 1e-12, 0.99, 60)])
    eps = np.finfo(float).eps
    for r in ratios.tolist():
        t = half_angle_for_ratio(r)
        expected = brentq(lambda t, r=r: sinc(t) - r, 0.0, math.pi / 2, xtol=1e-15, rtol=1e-15)
        assert abs(sinc(t) - r) <= 2 * eps, r  # as close as doubles allow
        # the same root as brentq's, to what the ratio's last bit can tell apart (t ~ sqrt(1 - r))
        assert abs(t - expected) <= 8 * eps / abs(dsinc(expected)) + 1e-15, r
    for p in _random_pouches(60, seed=3):
        target = 2 * p.length_m / math.pi
        stroke = stroke_limit_rad(p)
        if joint_chord_m(p, math.pi) >= target:
            assert math.isinf(stroke)
            continue
        expected = brentq(lambda phi, p=p, target=target: joint_chord_m(p, phi) - target, 0.0, math.pi, xtol=1e-15, rtol=1e-15)
        assert stroke == pytest.approx(expected, rel=1e-12), p
        limit = angle_limits(p).limit_rad
        peak, at = peak_torque_nm(p, 35 * KPA, limit)
        phis = np.linspace(0.0, limit, 2001)
        dense = [pouch_torque_nm(p, 35 * KPA, phi) for phi in phis]
        i = int(np.argmax(dense))
        lo, hi = phis[max(i - 1, 0)], phis[min(i + 1, len(phis) - 1)]
        polished = minimize_scalar(lambda phi, p=p: -pouch_torque_nm(p, 35 * KPA, phi), bounds=(lo, hi), method="bounded",
                                   options={"xatol": 1e-10})
        best = max(dense[i], -polished.fun)
        # a value of the curve (so no more than its true peak), no lower than scipy's polish
        assert pouch_torque_nm(p, 35 * KPA, at) == peak
        assert best * (1 - 1e-12) <= peak <= best * (1 + 1e-6), p


def test_stroke_limit_is_where_the_pouch_is_round():
    for model in MODELS:
        p = pouch(model=model, g_mm=2.0)
        limits = angle_limits(p)
        assert joint_chord_m(p, limits.stroke_rad) == pytest.approx(2 * p.length_m / math.pi, rel=1e-9)
        assert half_angle_at(p, limits.stroke_rad) == pytest.approx(math.pi / 2, abs=1e-5)


def test_collision_limits_of_both_models():
    # a narrow gap with a thick stack: the links meet before the pouch is round
    pin = angle_limits(pouch(l_mm=20, g_mm=0.5, h_mm=0.6))
    assert pin.collision_rad == pytest.approx(2 * math.atan(0.5 / (2 * 0.6)))
    assert pin.binding == "collision" and pin.limit_rad == pin.collision_rad
    arc = angle_limits(pouch(l_mm=20, g_mm=0.5, h_mm=0.6, model="arc_flexure"))
    assert arc.collision_rad == pytest.approx(0.5 / 0.6)
    assert arc.binding == "collision"
    # independent check of the pin collision: the link corners at the pouch plane meet at x = 0
    g, h = 0.5, 0.6
    corner = lambda phi: _rotate((g / 2, h), phi / 2)[0]  # noqa: E731
    phis = np.linspace(0.01, math.pi, 20001)
    first_cross = phis[np.argmax([corner(p) <= 0 for p in phis])]
    assert first_cross == pytest.approx(pin.collision_rad, abs=2e-4)
    # a wide gap: the stroke binds instead
    assert angle_limits(pouch(l_mm=8, g_mm=3, h_mm=0.444)).binding == "stroke"


def test_arc_concave_arc_vanishes_at_its_collision_limit():
    p = pouch(l_mm=10, g_mm=1.2, h_mm=0.4, model="arc_flexure")
    phi = angle_limits(p).collision_rad
    # concave-side arc length at the pouch plane: (g/phi - h) phi
    assert (p.gap_m / phi - p.offset_m) * phi == pytest.approx(0, abs=1e-15)


def test_limits_never_exceed_180_degrees():
    rng = np.random.default_rng(6)
    for _ in range(300):
        g = rng.uniform(0.3, 10)
        p = pouch(l_mm=g + rng.uniform(0.05, 40), w_mm=5, g_mm=g, h_mm=rng.uniform(0, 1.5),
                  model=MODELS[rng.integers(2)])
        limits = angle_limits(p)
        assert 0 < limits.limit_rad <= math.pi
        assert limits.limit_rad == min(limits.stroke_rad, limits.collision_rad, math.pi)
    # an arc flexure whose pouch is nearly all arc, on a thin stack, nears the fold-flat ceiling
    # (a semicircle of length l has chord 2l/pi) but the stroke still binds just below it
    flat = angle_limits(pouch(l_mm=10.01, g_mm=10, h_mm=0.001, model="arc_flexure"))
    assert flat.binding == "stroke" and math.radians(175) < flat.limit_rad < math.pi


# --- torque ------------------------------------------------------------------------------------


@pytest.mark.parametrize("model", MODELS)
def test_torque_is_pressure_times_volume_derivative(model):
    p = pouch(l_mm=8, w_mm=6, g_mm=1.5, h_mm=0.444, model=model)
    pressure = 35 * KPA
    stroke = angle_limits(p).stroke_rad
    for phi in np.linspace(0.15, 0.97 * stroke, 9):  # clear of the flat clamp
        d = 1e-6
        virtual_work = pressure * (volume_at_m3(p, phi + d) - volume_at_m3(p, phi - d)) / (2 * d)
        tension_times_arm = pouch_tension_n(pressure, p.length_m, p.width_m, half_angle_at(p, phi)) * moment_arm_m(p, phi)
        assert pouch_torque_nm(p, pressure, phi, clamp=False) == pytest.approx(virtual_work, rel=1e-5)
        assert pouch_torque_nm(p, pressure, phi) == pytest.approx(tension_times_arm, rel=1e-12)


@pytest.mark.parametrize("model", MODELS)
def test_torque_is_linear_in_pressure_and_width(model):
    narrow, wide = pouch(w_mm=4, model=model), pouch(w_mm=12, model=model)
    for phi in (0.0, 0.05, 0.5, 1.2):  # includes the clamped region
        base = pouch_torque_nm(narrow, 10 * KPA, phi)
        assert base > 0
        assert pouch_torque_nm(narrow, 37 * KPA, phi) == pytest.approx(3.7 * base, rel=1e-12)
        assert pouch_torque_nm(wide, 10 * KPA, phi) == pytest.approx(3 * base, rel=1e-12)


@pytest.mark.parametrize("model", MODELS)
def test_torque_falls_to_zero_at_the_stroke_limit(model):
    p = pouch(g_mm=1.5, model=model)
    stroke = angle_limits(p).stroke_rad
    peak = max(pouch_torque_nm(p, 35 * KPA, phi) for phi in np.linspace(0, stroke, 200))
    near = [pouch_torque_nm(p, 35 * KPA, stroke * (1 - e)) for e in (1e-2, 1e-3, 1e-4)]
    assert all(np.diff(near) < 0) and near[-1] < 1e-3 * peak
    assert pouch_torque_nm(p, 35 * KPA, min(stroke * 1.01, math.pi)) == 0.0


def test_flat_clamp_makes_blocked_torque_finite():
    p = pouch(l_mm=8, w_mm=8, h_mm=0.444)
    pressure = 35 * KPA
    assert math.isinf(pouch_torque_nm(p, pressure, 0.0, clamp=False))
    t_clamp = half_angle_for_ratio(1 - FLAT_CLAMP_CONTRACTION)
    expected = pressure * p.width_m * p.length_m * math.cos(t_clamp) / t_clamp * p.offset_m
    assert blocked_torque_nm(p, pressure) == pytest.approx(expected, rel=1e-12)
    # the clamp only touches bends flatter than 1 % contraction
    beyond = 0.3
    assert half_angle_at(p, beyond) > t_clamp
    assert pouch_torque_nm(p, pressure, beyond) == pouch_torque_nm(p, pressure, beyond, clamp=False)
    with pytest.raises(ValueError):
        pouch_torque_nm(p, pressure, -0.1)


# --- trends a designer relies on ---------------------------------------------------------------


@pytest.mark.parametrize("model", MODELS)
def test_longer_pouch_gives_more_stroke(model):
    strokes = [angle_limits(pouch(l_mm=l, g_mm=1.0, model=model)).stroke_rad for l in (2, 4, 8, 16, 32)]
    assert all(np.diff(strokes) > 0)


@pytest.mark.parametrize("model", MODELS)
def test_larger_offset_gives_less_stroke_and_more_torque_near_flat(model):
    offsets = (0.1, 0.2, 0.444, 0.8, 1.2)
    ps = [pouch(l_mm=8, g_mm=3.0, h_mm=h, model=model) for h in offsets]
    assert all(np.diff([angle_limits(p).stroke_rad for p in ps]) < 0)
    assert all(np.diff([blocked_torque_nm(p, 35 * KPA) for p in ps]) > 0)
    assert all(np.diff([pouch_torque_nm(p, 35 * KPA, math.radians(3), clamp=False) for p in ps]) > 0)


# --- from the design ---------------------------------------------------------------------------


def test_offsets_follow_the_stack():
    t = [layer.total_thickness_mm * MM for layer in THESIS_LAYERS]  # pouch, adh, fr4, adh, pouch
    h_top, h_bottom = pouch_offsets_m(THESIS_LAYERS)
    assert h_top == h_bottom == pytest.approx(t[0] / 2 + t[1] + t[2] + t[3] + t[4] / 2)
    top, bottom = pouch_offsets_m(THESIS_LAYERS, "rigid_midplane")
    assert top == pytest.approx(t[2] / 2 + t[1] + t[0] / 2) and bottom == pytest.approx(t[2] / 2 + t[3] + t[4] / 2)
    # an asymmetric stack: only the rigid-midplane axis tells the faces apart
    layers = list(THESIS_LAYERS)
    layers[0] = Layer(name="pouch_top", role="pouch", material="tpu", thickness_mm=0.1, plies=2)
    a_top, a_bottom = pouch_offsets_m(tuple(layers), "rigid_midplane")
    assert a_top > a_bottom
    o_top, o_bottom = pouch_offsets_m(tuple(layers))
    assert o_top == o_bottom > h_top


def test_lumped_parameters_from_geometry():
    design = design_with()
    joint = design.joints[0]
    lp = lumped_parameters(design, joint)
    assert lp.sources == {
        "c_k0_nm_per_rad_psi": "geometry", "c_k1_nm_per_rad_psi": "geometry",
        "c_b0_nms_per_rad_psi": "default", "c_b1_nms_per_rad_psi": "default",
        "theta_min_rad": "geometry", "theta_max_rad": "geometry",
    }
    assert lp.c_b0_nms_per_rad_psi == lp.c_b1_nms_per_rad_psi == DEFAULT_DAMPING_NMS_PER_RAD_PSI
    h, _ = pouch_offsets_m(design.layers)
    p = pouch(l_mm=8, w_mm=8, g_mm=1.0, h_mm=h / MM)
    limit = angle_limits(p).limit_rad
    assert lp.theta_max_rad == pytest.approx(limit) and lp.theta_min_rad == pytest.approx(-limit)
    assert 0 < lp.theta_max_rad < math.pi
    # work-equivalent: the linear spring c P (theta_max - phi) does the pouch's work over the stroke
    work_per_pa, _ = quad(lambda phi: pouch_torque_nm(p, 1.0, phi, clamp=False), 0, limit, limit=200, points=[1e-6, 1e-3])
    c_si = 2 * work_per_pa / limit**2
    assert lp.c_k0_nm_per_rad_psi == pytest.approx(c_si * PA_PER_PSI, rel=1e-4)
    assert lp.c_k1_nm_per_rad_psi == pytest.approx(lp.c_k0_nm_per_rad_psi)
    # mm-scale geometry gives far less than the thesis's identified 0.5 N m/(rad psi)
    assert lp.c_k0_nm_per_rad_psi < 0.01


def test_identified_values_override_geometry_and_say_so():
    geometric = lumped_parameters(design_with(), design_with().joints[0])
    design = design_with({"identified": {"c_k0_nm_per_rad_psi": 0.5, "c_b1_nms_per_rad_psi": 3e-4,
                                         "theta_max_deg": 60}})
    lp = lumped_parameters(design, design.joints[0])
    assert lp.c_k0_nm_per_rad_psi == 0.5 and lp.sources["c_k0_nm_per_rad_psi"] == "identified"
    assert lp.c_b1_nms_per_rad_psi == 3e-4 and lp.sources["c_b1_nms_per_rad_psi"] == "identified"
    assert lp.theta_max_rad == pytest.approx(math.radians(60)) and lp.sources["theta_max_rad"] == "identified"
    # what was not identified still comes from geometry or the default
    assert lp.c_k1_nm_per_rad_psi == geometric.c_k1_nm_per_rad_psi and lp.sources["c_k1_nm_per_rad_psi"] == "geometry"
    assert lp.theta_min_rad == geometric.theta_min_rad and lp.sources["theta_min_rad"] == "geometry"
    assert lp.c_b0_nms_per_rad_psi == DEFAULT_DAMPING_NMS_PER_RAD_PSI and lp.sources["c_b0_nms_per_rad_psi"] == "default"
    entry = joints_report(design)[0]
    assert entry["sources"]["c0"] == "identified" and entry["binding_max"] == "identified"
    assert entry["c0"] == 0.5 and entry["c0_geometry"] == pytest.approx(geometric.c_k0_nm_per_rad_psi, rel=1e-5)


def test_identified_limit_crossing_the_geometric_one_is_a_located_error():
    design = design_with({"identified": {"theta_min_deg": 120}})
    with pytest.raises(DesignError) as err:
        lumped_parameters(design, design.joints[0])
    assert "identified.theta_min_deg" in err.value.render()


def test_pouch_not_longer_than_gap_is_a_located_error():
    design = design_with({"gap_mm": 9.0})
    with pytest.raises(DesignError) as err:
        analyse_joint(design, design.joints[0])
    assert "pouch.length_mm" in err.value.render() and "exceed the gap" in err.value.render()


def test_joint_model_and_rated_pressure_come_from_joint_then_design():
    by_design = design_with(joint_model="arc_flexure", rated_pressure_kpa=20)
    a = analyse_joint(by_design, by_design.joints[0])
    assert a.geometry.model == "arc_flexure" and a.geometry.rated_pressure_pa == 20 * KPA
    by_joint = design_with({"model": "pin_hinge", "rated_pressure_kpa": 40}, joint_model="arc_flexure")
    b = analyse_joint(by_joint, by_joint.joints[0])
    assert b.geometry.model == "pin_hinge" and b.top.blocked_torque_nm == pytest.approx(2 * a.top.blocked_torque_nm)
    assert a.top.limits.collision_rad != b.top.limits.collision_rad


# --- report and plot ---------------------------------------------------------------------------


def test_joints_report_is_json_with_units_and_signs():
    design = design_with(rated_pressure_kpa=30)
    entries = json.loads(json.dumps(joints_report(design)))
    (e,) = entries
    assert e["name"] == "j1" and e["model"] == "pin_hinge"
    assert e["theta_max_deg"] > 0 > e["theta_min_deg"]
    assert e["binding_max"] in ("stroke", "collision", "fold_flat")
    assert e["units"]["c0"] == "N m/(rad psi)" and e["units"]["blocked_torque_nmm"] == "N mm"
    analysis = analyse_joint(design, design.joints[0])
    assert e["blocked_torque_nmm"]["top"] == pytest.approx(analysis.top.blocked_torque_nm * 1e3, rel=1e-5)
    assert e["rated_pressure_kpa"] == 30
    assert e["limits_deg"]["top"]["fold_flat"] == 180
    assert e["peak_torque_nmm"]["top"] >= e["blocked_torque_nmm"]["top"]
    console = Console(record=True, width=200)
    console.print(joints_table(design))
    text = console.export_text()
    assert "j1" in text and f"{e['theta_max_deg']:+.1f}" in text


def test_joints_png_is_deterministic_with_a_panel_per_joint_design(tmp_path):
    data = copy.deepcopy(MINIMAL)
    second = copy.deepcopy(data["linkage"]["chain"]["links"][0])
    second["name"], second["joint"]["name"], second["joint"]["model"] = "l2", "j2", "arc_flexure"
    data["linkage"]["chain"]["links"].append(second)
    design = design_from_data(data)
    a, b = tmp_path / "a.png", tmp_path / "b.png"
    write_joints_png(design, a)
    write_joints_png(design, b)
    assert a.read_bytes() == b.read_bytes()
    image = Image.open(io.BytesIO(a.read_bytes())).convert("RGB")
    # two joint designs (pin hinge, arc flexure): two panels stacked, a line of small print below
    assert image.width == PANEL_SIZE_PX[0] and 2 * PANEL_SIZE_PX[1] < image.height < 2.2 * PANEL_SIZE_PX[1]
    assert b"Software" not in a.read_bytes()
    pixels = np.asarray(image).reshape(-1, 3).astype(int)
    for colour in pressure_colours():  # a curve at each of 25, 50, 75 and 100 % of the rated pressure
        rgb = np.array([int(colour[i : i + 2], 16) for i in (1, 3, 5)])
        for half in (pixels[: len(pixels) // 2], pixels[len(pixels) // 2 :]):  # in both panels
            assert (np.abs(half - rgb).max(axis=1) <= 12).sum() > 100, colour


def test_check_reports_joints_in_json_and_table():
    from laminate.pneumatics.pumps import sustained_pressures_kpa

    runner = CliRunner()
    path = DESIGNS / "manipulator_3dof.yaml"
    result = runner.invoke(app, ["check", str(path), "--json"])
    assert result.exit_code == 0, result.output
    joints = json.loads(result.stdout)["joints"]
    design = load_design(path)
    assert [j["name"] for j in joints] == [j.name for j in design.joints]
    assert joints == json.loads(json.dumps(joints_report(design, sustained_pressures_kpa(design))))
    human = runner.invoke(app, ["check", str(path)])
    assert human.exit_code == 0 and "joints" in human.output and "stroke" in human.output
