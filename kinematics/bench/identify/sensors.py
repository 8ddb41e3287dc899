"""The sensor lines of eq (8) against the reference angle, in both regimes.

Each sensor is fitted in the simulator's form (:mod:`kinematics.plant.sensors`): one offset at
0 rad and a slope on each side, ``Vs0 = off0 - ext0 min(theta, 0) - comp0 max(theta, 0)`` and
``Vs1 = off1 + ext1 max(theta, 0) + comp1 min(theta, 0)``, linear in the three; hysteresis and
noise are what is left, and their variance about the dominant line is S_V (thesis 3.2: "the
variance encapsulates both"). Eq (8)'s lines are the extension ones: ``ct1 = -ext0, ct2 = off0,
cb1 = ext1, cb2 = off1``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kinematics.bench.identify.data import Segment
from kinematics.bench.identify.stats import Estimate, rms, standard_errors

MIN_SAMPLES_PER_SIDE = 50
PLOTTED = 3000


@dataclass(frozen=True)
class SensorFit:
    ct1_v_per_rad: Estimate
    ct2_v: Estimate
    cb1_v_per_rad: Estimate
    cb2_v: Estimate
    compression_top_v_per_rad: Estimate
    compression_bottom_v_per_rad: Estimate
    s_v0_v2: float
    s_v1_v2: float
    residual_v: float
    samples: int
    data: tuple[np.ndarray, np.ndarray, np.ndarray]
    """(angle rad, Vs0, Vs1) of up to PLOTTED samples"""

    def values(self) -> dict[str, Estimate]:
        return {"ct1_v_per_rad": self.ct1_v_per_rad, "ct2_v": self.ct2_v, "cb1_v_per_rad": self.cb1_v_per_rad,
                "cb2_v": self.cb2_v, "s_v0_v2": Estimate(self.s_v0_v2, float("nan")),
                "s_v1_v2": Estimate(self.s_v1_v2, float("nan")),
                "compression_top_v_per_rad": self.compression_top_v_per_rad,
                "compression_bottom_v_per_rad": self.compression_bottom_v_per_rad}


def _line(design: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    coef, *_ = np.linalg.lstsq(design, v, rcond=None)
    resid = v - design @ coef
    return coef, standard_errors(design, resid), resid


def fit_sensors(segments: list[Segment], joint: int) -> SensorFit | None:
    """The joint's two sensor models from every segment where it has a reference; None without."""
    th, v0, v1 = [], [], []
    for seg in segments:
        if seg.from_reference[joint]:
            th.append(seg.angle_rad[:, joint])
            v0.append(seg.sensor_v[:, joint, 0])
            v1.append(seg.sensor_v[:, joint, 1])
    if not th:
        return None
    theta, vs0, vs1 = np.concatenate(th), np.concatenate(v0), np.concatenate(v1)
    neg, pos = np.minimum(theta, 0.0), np.maximum(theta, 0.0)
    if (theta < 0).sum() < MIN_SAMPLES_PER_SIDE or (theta > 0).sum() < MIN_SAMPLES_PER_SIDE:
        raise ValueError("the joint never went far enough to both sides of 0 for the sensors' two regimes")
    one = np.ones_like(theta)
    (off0, ext0, comp0), err0, res0 = _line(np.column_stack([one, -neg, -pos]), vs0)
    (off1, ext1, comp1), err1, res1 = _line(np.column_stack([one, pos, neg]), vs1)
    top = vs0 > vs1
    stride = max(1, theta.size // PLOTTED)
    s_v0 = float(np.var(res0[top])) if top.any() else float("nan")
    s_v1 = float(np.var(res1[~top])) if (~top).any() else float("nan")
    return SensorFit(Estimate(-ext0, err0[1]), Estimate(off0, err0[0]), Estimate(ext1, err1[1]), Estimate(off1, err1[0]),
                     Estimate(comp0, err0[2]), Estimate(comp1, err1[2]), s_v0, s_v1,
                     rms(np.concatenate([res0, res1])), int(theta.size), (theta[::stride], vs0[::stride], vs1[::stride]))
