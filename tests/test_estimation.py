"""Sensors (8), the deterministic estimate (15) and the Bayes filter of Algorithm 1."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kinematics.control.estimation import (
    EstimatorParams,
    bayes_estimate,
    calibrate_estimator,
    deterministic_estimate,
    estimator_params_for,
)
from kinematics.plant.pouch import TABLE2_JOINT, equilibrium_angle
from kinematics.plant.sensors import (
    DEFAULT_SENSORS,
    DualSensorParams,
    SensorParams,
    SensorState,
    dominant_fit,
    draw_noise,
    measure,
)
from kinematics.sim.joint_tasks import Plant
from kinematics.studies.reproduce import estimator_experiment
from kinematics.studies.results import QUICK_SETTINGS

QUIET = DualSensorParams(SensorParams(noise_std_v=0.0, hysteresis_rad=0.0), SensorParams(noise_std_v=0.0, hysteresis_rad=0.0))


def test_sensor_in_extension_is_larger_and_steeper():
    for th in (-1.0, -0.3, 0.2, 1.1):
        _, v0, v1 = measure(QUIET, SensorState(th, th), th)
        top_dominates = v0 > v1
        assert top_dominates == (th < 0)  # top sensor stretched for negative angles (thesis Fig. 7)
    # slopes: extension 2 V/rad, compression 0.4 V/rad
    _, a0, _ = measure(QUIET, SensorState(), -0.5)
    _, b0, _ = measure(QUIET, SensorState(), 0.5)
    assert (a0 - 0.5, 0.5 - b0) == pytest.approx((1.0, 0.2))


def test_hysteresis_is_a_play_operator():
    s = DualSensorParams(SensorParams(noise_std_v=0.0, hysteresis_rad=0.05), SensorParams(noise_std_v=0.0, hysteresis_rad=0.05))
    state = SensorState(0.3, 0.3)
    state, _, up = measure(s, state, 0.5)  # rising: lags by the half-width
    state, _, back = measure(s, state, 0.47)  # small reversal: inside the dead band, no change
    assert up == pytest.approx(0.5 + 2.0 * 0.45)
    assert back == up


def test_noise_is_seeded():
    a = draw_noise(DEFAULT_SENSORS, np.random.default_rng(7), 100)
    b = draw_noise(DEFAULT_SENSORS, np.random.default_rng(7), 100)
    c = draw_noise(DEFAULT_SENSORS, np.random.default_rng(8), 100)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert a.std() == pytest.approx(0.03, rel=0.3)


def test_deterministic_estimate_inverts_the_dominant_line():
    est = estimator_params_for(QUIET)
    for th in np.linspace(-1.4, 1.4, 15):
        _, v0, v1 = measure(QUIET, SensorState(th, th), float(th))
        assert deterministic_estimate(est, v0, v1) == pytest.approx(th, abs=1e-12)


def _filter_case(s_w: float, s_v: float) -> tuple[float, float, float]:
    ct1, ct2, cb1, cb2 = dominant_fit(DEFAULT_SENSORS)
    est = EstimatorParams(ct1, ct2, cb1, cb2, s_v, s_v, s_w)
    p0, p1 = 1.4, 0.6
    vs0, vs1 = 0.45, 1.3  # bottom sensor dominant, reading an angle off the prediction
    return (bayes_estimate(est, TABLE2_JOINT, p0, p1, vs0, vs1),
            deterministic_estimate(est, vs0, vs1),
            equilibrium_angle(TABLE2_JOINT, p0, p1))


def test_filter_tends_to_the_deterministic_estimate_as_process_variance_grows():
    errs = []
    for s_w in (1e-4, 1e-2, 1.0, 1e2, 1e6):
        mu, det, _pred = _filter_case(s_w, 1e-3)
        errs.append(abs(mu - det))
    assert errs == sorted(errs, reverse=True)
    assert errs[-1] < 1e-8 and errs[0] > 0.1


def test_filter_tends_to_the_prediction_as_sensor_variance_grows():
    errs = []
    for s_v in (1e-4, 1e-2, 1.0, 1e2, 1e6):
        mu, _det, pred = _filter_case(1e-3, s_v)
        errs.append(abs(mu - pred))
    assert errs == sorted(errs, reverse=True)
    assert errs[-1] < 1e-8 and errs[0] > 0.1


def test_filter_lies_between_prediction_and_sensor():
    mu, det, pred = _filter_case(1e-3, 1e-3)
    assert min(det, pred) < mu < max(det, pred)


def test_filter_without_pressure_falls_back_to_the_sensor():
    est = estimator_params_for(DEFAULT_SENSORS)
    assert bayes_estimate(est, TABLE2_JOINT, 0.0, 0.0, 0.3, 1.1) == deterministic_estimate(est, 0.3, 1.1)


def test_calibration_recovers_the_sensor_lines():
    rng = np.random.default_rng(0)
    th = np.sin(np.linspace(0, 6 * math.pi, 6000)) * 1.2
    noise = draw_noise(DEFAULT_SENSORS, rng, th.size)
    state = SensorState(th[0], th[0])
    v = np.empty((th.size, 2))
    for i, t in enumerate(th):
        state, a, b = measure(DEFAULT_SENSORS, state, float(t), (noise[i, 0], noise[i, 1]))
        v[i] = a, b
    # pressures that put theta(P) exactly on theta: the motion model is perfect here
    p1 = np.ones_like(th)
    p0 = (th - TABLE2_JOINT.theta_min_rad) / (TABLE2_JOINT.theta_max_rad - th)
    est = calibrate_estimator(TABLE2_JOINT, th, p0, p1, v[:, 0], v[:, 1])
    assert est.ct1_v_per_rad == pytest.approx(-2.0, rel=0.03)
    assert est.cb1_v_per_rad == pytest.approx(2.0, rel=0.03)
    assert est.ct2_v == pytest.approx(0.5, abs=0.02)
    assert est.s_v0_v2 == pytest.approx(0.03**2 + (2 * 0.01) ** 2 / 3, rel=0.3)
    assert est.s_w_rad2 < 1e-20


def test_reproduction_filter_beats_the_deterministic_estimate():
    result, run = estimator_experiment(Plant(), QUICK_SETTINGS)
    det, fil = result.deterministic_rms_deg, result.filter_rms_deg
    assert fil < det and result.filter_reduction == pytest.approx(1 - fil / det)
    assert 0.5 < det < 2.0  # the sensor defaults were chosen for ~1 deg (thesis: ~1.06 deg)
    # a 10 % model error erodes the filter's advantage
    assert result.mismatched_filter_rms_deg > fil
    assert run.theta_rad.min() < -0.3 and run.theta_rad.max() > 0.3  # both sensors dominate somewhere
    assert result.calibration.s_w_rad2 > 0
