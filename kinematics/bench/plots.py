"""The plots ``laminate simulate`` writes, drawn from a bench log: the measured run is put in the
simulators' run types and handed to their plotting functions. The joint angle shown as
"actual" (and as ground truth of the estimate) is the reference channel where the joint has
one, else the Bayes estimate; what was not measured (rates, pump states) is NaN."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from kinematics.bench.log import Log
from kinematics.bench.model import BenchModel
from kinematics.robot.kinematics import tip_position
from kinematics.sim.chain import ChainRun, ChainSimConfig
from kinematics.sim.chain_tasks import ChainTrajectory
from kinematics.sim.joint import JointRun


def _angles(log: Log) -> np.ndarray:
    return np.where(np.isfinite(log.reference_rad), log.reference_rad, log.estimate_rad)


def _stiffness(model: BenchModel, log: Log) -> np.ndarray:
    c0 = np.array([j.c_k0_nm_per_rad_psi for j in model.joints])
    c1 = np.array([j.c_k1_nm_per_rad_psi for j in model.joints])
    return c0 * log.pressure_psi[:, :, 0] + c1 * log.pressure_psi[:, :, 1]


def joint_run(model: BenchModel, log: Log, deterministic_rad: np.ndarray) -> JointRun:
    nan = np.full(log.t_s.size, np.nan)
    pressure = log.pressure_psi[:, 0]
    return JointRun(
        t_s=log.t_s, theta_rad=_angles(log)[:, 0], omega_rad_s=nan, tau_m_nm=np.full((log.t_s.size, 2), np.nan),
        w_rad_s=np.full((log.t_s.size, 2), np.nan), pressure_psi=pressure, pressure_meas_psi=pressure,
        sensor_v=log.sensor_v[:, 0], theta_det_rad=deterministic_rad[:, 0], theta_filter_rad=log.estimate_rad[:, 0],
        theta_eq_rad=nan, k_eq_nm_per_rad=_stiffness(model, log)[:, 0], voltage_v=log.volts[:, 0],
        pressure_demand_psi=np.full((log.t_s.size, 2), np.nan), theta_des_rad=log.theta_des_rad[:, 0],
        k_des_nm_per_rad=log.k_des_nm_per_rad[:, 0], feedback="filter",
    )


def chain_run(model: BenchModel, log: Log) -> ChainRun:
    q = _angles(log)
    trajectory = ChainTrajectory(log.t_s, log.theta_des_rad, log.k_des_nm_per_rad, None, "bench")
    tips = np.array([tip_position(model.chain, qk) for qk in q]) if q.size else np.zeros((0, 3))
    swap = lambda a: np.transpose(a, (0, 2, 1))  # noqa: E731 - (T, n, 2) -> (T, 2, n)
    return ChainRun(trajectory, log.t_s, q, np.full_like(q, np.nan), log.estimate_rad, swap(log.pressure_psi),
                    np.full_like(swap(log.pressure_psi), np.nan), swap(log.volts), tips, _stiffness(model, log),
                    model.names, ChainSimConfig(), {})


def write_plots(model: BenchModel, log: Log, record: Any, out_dir: Path) -> list[str]:
    """The design's simulate plots of this run into ``out_dir``; their file names."""
    if log.t_s.size < 2:
        return []
    title = f"{model.design.name} on the bench"
    if model.single:
        from kinematics.view import joint_plots

        det = np.array(record.deterministic_rad, dtype=float).reshape(-1, 1)
        run = joint_run(model, log, det)
        has_task = bool(np.isfinite(log.theta_des_rad).any())
        return [
            joint_plots.plot_tracking(run, out_dir / "tracking.png", title, stiffness=True).name,
            joint_plots.plot_estimation(run, out_dir / "estimate.png", title, show_desired=has_task).name,
            joint_plots.plot_pump(run, out_dir / "pump.png", title).name,
        ]
    from kinematics.view.chain_plots import plot_joints, plot_pressures, plot_tip

    chain = chain_run(model, log)
    return [plot_joints(chain, out_dir / "joints.png", title).name, plot_pressures(chain, out_dir / "pressures.png", title).name,
            plot_tip(chain, out_dir / "tip.png", title).name]
