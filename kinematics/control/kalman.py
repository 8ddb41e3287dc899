"""A Kalman filter of one joint's angle and rate that predicts with equation (4) (docs/model.md §2,
§3): the dynamic estimator the chain runs by default, beside Algorithm 1.

State ``[theta rad, omega rad/s]``, covariance ``[[p00, p01], [p01, p11]]``. Prediction over one
control period: the joint's own dynamics (4) at the measured pouch pressures,

    J theta'' = k0 (theta_max - theta) + k1 (theta_min - theta) - k_h theta - b omega - tau_load

(``k_j = c_kj P_j``, ``b = c_b0 P0 + c_b1 P1`` plus the hinge's ``b_h``, ``tau_load`` the torque
the rest of the chain asks of the joint: its inverse dynamics along the reference), stepped by the
same linearly implicit Euler as the chain plant (:mod:`kinematics.plant.chain_dynamics`), stable
for any stiffness-to-inertia ratio. Process noise: a torque disturbance of standard deviation
``torque_std_nm`` each period, for what the decentralised model leaves out (coupling, the
configuration the chain is actually in). Update: the dominant sensor's line (8) with its variance,
as Algorithm 1, except that a reading more than :data:`INNOVATION_GATE` standard deviations off
widens the prediction's covariance until it fits (so a model that has lost the joint recovers in a
few periods instead of biasing it). The first reading initialises it ((15), zero rate); the angle
never leaves the
joint limits (the estimate is projected onto them, and a rate pushing further out is zeroed).
"""

from __future__ import annotations

import numpy as np

from kinematics.control.estimation import dominant_sensor
from kinematics.plant.compiled import kernel

# Estimator state per joint (the controller bank's rows): angle, rate, the covariance's three
# entries, started (0/1).
(X_THETA, X_OMEGA, X_P00, X_P01, X_P11, X_STARTED) = range(6)
N_ESTIMATOR_STATE = 6
# Rate variance the filter starts with, (rad/s)^2: the joint starts at rest, give or take 1 rad/s.
INITIAL_RATE_VARIANCE = 1.0
# A reading further than this many standard deviations from the prediction widens the prediction's
# variance to fit it (the sensor's noise and hysteresis stay within ~1 sigma).
INNOVATION_GATE = 3.0


@kernel
def kalman_step(x: np.ndarray, vs0_v: float, vs1_v: float, k0_nm_per_rad: float, k1_nm_per_rad: float,
                b_nms_per_rad: float, theta_min_rad: float, theta_max_rad: float, passive_k_nm_per_rad: float,
                inertia_kg_m2: float, load_nm: float, dt_s: float, ct1_v_per_rad: float, ct2_v: float, s_v0_v2: float,
                cb1_v_per_rad: float, cb2_v: float, s_v1_v2: float,
                torque_std_nm: float) -> None:  # pragma: no cover - compiled
    """One period of the filter on state ``x`` (laid out by the ``X_*`` indices), in place."""
    c1, c2, s_v, v_max = dominant_sensor(vs0_v, vs1_v, ct1_v_per_rad, ct2_v, s_v0_v2, cb1_v_per_rad, cb2_v, s_v1_v2)
    if x[X_STARTED] < 0.5:
        x[X_THETA] = min(max((v_max - c2) / c1, theta_min_rad), theta_max_rad)
        x[X_OMEGA] = 0.0
        x[X_P00] = s_v / (c1 * c1)
        x[X_P01] = 0.0
        x[X_P11] = INITIAL_RATE_VARIANCE
        x[X_STARTED] = 1.0
        return
    k = k0_nm_per_rad + k1_nm_per_rad + passive_k_nm_per_rad
    tau0 = k0_nm_per_rad * theta_max_rad + k1_nm_per_rad * theta_min_rad - load_nm
    jd = inertia_kg_m2 + dt_s * b_nms_per_rad + dt_s * dt_s * k
    th, om = x[X_THETA], x[X_OMEGA]
    om_next = om + (dt_s * (tau0 - k * th - b_nms_per_rad * om) - dt_s * dt_s * k * om) / jd
    th_next = th + dt_s * om_next
    # F = d(theta+, omega+)/d(theta, omega), and g the input vector of a torque
    f10 = -dt_s * k / jd
    f11 = inertia_kg_m2 / jd
    f00 = 1.0 + dt_s * f10
    f01 = dt_s * f11
    g1 = dt_s / jd
    g0 = dt_s * g1
    a, b, d = x[X_P00], x[X_P01], x[X_P11]
    q = torque_std_nm * torque_std_nm
    fp00 = f00 * a + f01 * b
    fp01 = f00 * b + f01 * d
    fp10 = f10 * a + f11 * b
    fp11 = f10 * b + f11 * d
    p00 = fp00 * f00 + fp01 * f01 + g0 * g0 * q
    p01 = fp00 * f10 + fp01 * f11 + g0 * g1 * q
    p11 = fp10 * f10 + fp11 * f11 + g1 * g1 * q
    # update with the dominant sensor: y = c1 theta + c2
    s = c1 * c1 * p00 + s_v
    innovation = v_max - (c1 * th_next + c2)
    if innovation * innovation > INNOVATION_GATE * INNOVATION_GATE * s:
        # the model has lost the joint (a fall, a stop, a load it does not know): widen its
        # uncertainty until the reading fits again, so the filter recovers in a few periods
        inflate = innovation * innovation / (INNOVATION_GATE * INNOVATION_GATE * s)
        p00 *= inflate
        p01 *= inflate
        p11 *= inflate
        s = c1 * c1 * p00 + s_v
    k0 = p00 * c1 / s
    k1 = p01 * c1 / s
    th_next += k0 * innovation
    om_next += k1 * innovation
    x[X_P00] = p00 - k0 * c1 * p00
    x[X_P01] = p01 - k0 * c1 * p01
    x[X_P11] = p11 - k1 * c1 * p01
    if th_next < theta_min_rad:
        th_next = theta_min_rad
        om_next = max(om_next, 0.0)
    elif th_next > theta_max_rad:
        th_next = theta_max_rad
        om_next = min(om_next, 0.0)
    x[X_THETA] = th_next
    x[X_OMEGA] = om_next
