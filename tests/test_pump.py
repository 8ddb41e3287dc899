"""Pump and channel dynamics (18)-(21): analytic gain and modes, exact ZOH, limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from kinematics.plant.pump import (
    TABLE2_PUMP,
    PumpChannelParams,
    continuous_matrices,
    dc_gain_psi_per_v,
    discretize,
    frequency_response,
    identify_pump_map,
    modes,
    saturate_voltage,
    steady_state,
    step,
)


def test_dc_gain_matches_the_analytic_value_and_a_p():
    p = TABLE2_PUMP
    analytic = (p.k_p_psi_per_nm * p.K_t_nm_per_a * p.b_m_nms_per_rad
                / (p.R_m_ohm * p.b_m_nms_per_rad + p.K_t_nm_per_a * p.K_v_v_s_per_rad))
    assert dc_gain_psi_per_v(p) == pytest.approx(analytic)
    assert analytic == pytest.approx(0.2)  # the b_m assumption: A_p[0,0] of eq (7)
    assert steady_state(p, 7.0)[2] == pytest.approx(0.2 * 7.0)
    assert abs(frequency_response(p, 1e-6)) == pytest.approx(0.2, rel=1e-6)
    other = PumpChannelParams(b_m_nms_per_rad=3.0, k_p_psi_per_nm=0.7)
    assert dc_gain_psi_per_v(other) == pytest.approx(0.7 * 2 * 3 / (3 + 4))


def test_modes_match_the_eigenvalues_and_the_analytic_formulas():
    p = TABLE2_PUMP
    a, _ = continuous_matrices(p)
    eig = np.sort_complex(np.linalg.eigvals(a))
    md = modes(p)
    assert np.sort_complex(np.array(md.poles_rad_s)) == pytest.approx(eig)
    # s^2 + (R/L + b/J) s + (R b + Kt Kv)/(L J): wn^2 = 5 / 0.32, 2 zeta wn = 2.5 + 1.25
    assert md.pump_natural_frequency_rad_s == pytest.approx(math.sqrt(5 / 0.32))
    assert md.pump_damping_ratio == pytest.approx(3.75 / (2 * math.sqrt(5 / 0.32)))
    assert md.channel_time_constant_s == pytest.approx(0.01 * 0.08)
    assert all(z.real < 0 for z in eig)


def test_the_printed_back_emf_sign_would_be_unstable():
    a, _ = continuous_matrices(TABLE2_PUMP)
    printed = a.copy()
    printed[0, 1] = -printed[0, 1]  # '+' on the back-EMF term, as printed in (18)
    printed[1, 0] = 1.0  # '1' where 1/J_m belongs
    assert max(np.linalg.eigvals(printed).real) > 0


def test_zoh_is_exact():
    p = TABLE2_PUMP
    dt = 1e-3
    d = discretize(p, dt)
    a, b = continuous_matrices(p)
    assert np.array(d.ad) == pytest.approx(scipy.linalg.expm(a * dt), abs=1e-14)
    _ad, bd, *_ = scipy.signal.cont2discrete((a, b[:, None], np.eye(3), np.zeros((3, 1))), dt, method="zoh")
    assert np.array(d.bd) == pytest.approx(bd[:, 0], abs=1e-14)
    # block-triangular A: the pouch pressure decays with exactly exp(-dt / (R_f C_f))
    assert d.ad[2][2] == pytest.approx(math.exp(-dt / (0.01 * 0.08)), rel=1e-12)
    # any step size: 10 steps of dt equal one step of 10 dt
    d10 = discretize(p, 10 * dt)
    x = (0.3, -0.2, 0.4)
    y = x
    for _ in range(10):
        y = step(d, *y, 7.0)
    z = step(d10, *x, 7.0)
    assert y == pytest.approx(z, abs=1e-12)


def test_step_response_has_the_analytic_gain_and_ringing_period():
    p = TABLE2_PUMP
    d = discretize(p, 1e-3)
    x = (0.0, 0.0, 0.0)
    ps = []
    for _ in range(15000):
        x = step(d, *x, 10.0)
        ps.append(x[2])
    assert ps[-1] == pytest.approx(0.2 * 10.0, rel=1e-6)
    dev = np.array(ps) - 2.0
    crossings = np.nonzero(np.diff(np.sign(dev)) != 0)[0]
    md = modes(p)
    wd = md.pump_natural_frequency_rad_s * math.sqrt(1 - md.pump_damping_ratio**2)
    half_periods = np.diff(crossings[:4]) * 1e-3
    assert half_periods == pytest.approx(math.pi / wd, rel=0.01)


def test_voltage_saturates_and_pressure_never_goes_negative():
    d = discretize(TABLE2_PUMP, 1e-3)
    x = (1.0, 2.0, 0.5)
    assert step(d, *x, 100.0) == step(d, *x, 12.0)
    assert step(d, *x, -5.0) == step(d, *x, 0.0)
    assert saturate_voltage(13) == 12 and saturate_voltage(-1) == 0 and saturate_voltage(3.5) == 3.5
    # drive hard, then cut the supply: the spinning motor brakes (negative torque) but the pouch
    # only vents to zero
    x = (0.0, 0.0, 0.0)
    pmin = 0.0
    torques = []
    for k in range(8000):
        x = step(d, *x, 12.0 if k < 3000 else 0.0)
        pmin = min(pmin, x[2])
        torques.append(x[0])
        assert all(math.isfinite(v) for v in x)
    assert min(torques) < 0  # the linear model would have pulled the pouch negative
    assert pmin == 0.0


def test_identified_pump_map_is_diagonal_with_each_channels_gain():
    a = identify_pump_map((TABLE2_PUMP, PumpChannelParams(b_m_nms_per_rad=8.0 / 3.0)))
    assert a == pytest.approx(np.array([[0.2, 0.0], [0.0, 0.4]]), abs=1e-9)


def test_compiled_kernels_are_cached_by_the_sources_of_every_module(tmp_path):
    """A compiled loop calls kernels of other modules, and numba keys its cache by one file: the
    cache folder is named by all the sources, so editing any kernel starts a fresh cache."""
    from kinematics.plant.compiled import source_keyed_cache_dir

    (tmp_path / "plant").mkdir()
    kernel_file = tmp_path / "plant" / "sensors.py"
    kernel_file.write_text("def f(x):\n    return x + 1.0\n")
    (tmp_path / "loop.py").write_text("from plant.sensors import f\n")
    before = source_keyed_cache_dir(tmp_path)
    assert source_keyed_cache_dir(tmp_path) == before
    kernel_file.write_text("def f(x):\n    return x + 100.0\n")
    assert source_keyed_cache_dir(tmp_path) != before
