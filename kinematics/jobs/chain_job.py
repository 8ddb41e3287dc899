"""One ``laminate simulate`` run of a whole chain: task -> simulation -> plots, animation, metrics.

The command line parses options into a :class:`ChainJob`; :func:`run_chain_job` does the rest and
writes ``joints.png``, ``pressures.png``, ``tip.png``, ``metrics.json`` and (unless the run is
shown live) ``simulation.html``: a standalone meshcat animation of the simulated motion with the
desired tip path drawn.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pinocchio as pin

from kinematics.jobs.trajectory_csv import ROW_PERIOD_S, TRAJECTORY_CSV, joint_columns, tip_columns, write_trajectory_csv
from kinematics.plant.chain_dynamics import (
    DEFAULT_GRAVITY_DIRECTION,
    PASSIVE_DAMPING_NMS_PER_RAD,
    PASSIVE_STIFFNESS_NM_PER_RAD,
    STOP_DAMPING_NMS_PER_RAD,
    STOP_STIFFNESS_NM_PER_RAD,
    gravity_vector,
)
from kinematics.plant.pump import PumpChannelParams, dc_gain_psi_per_v, modes
from kinematics.robot.chain import Chain, build_chain
from kinematics.sim import defaults
from kinematics.sim.chain import ChainRun, ChainSimConfig, simulate_chain
from kinematics.sim.chain_tasks import ChainTrajectory, circle_task, points_task, sine_task, step_task, via_task
from kinematics.sim.design_plant import ChainModel, chain_model
from kinematics.sim.errors import TaskError
from kinematics.sim.feasibility import check_feasible, path_demand
from kinematics.sim.weak_results import chain_warnings
from kinematics.view.viewer import FPS
from laminate.joint_physics.units import KPA_PER_PSI
from laminate.layout.layers.paths import Laminate

ChainTaskName = Literal["step", "sine", "circle", "points", "via"]
SIMULATION_HTML = "simulation.html"


@dataclass(frozen=True)
class ChainJob:
    task: ChainTaskName
    controller: str = "model-based"
    estimator: str = "kalman"
    duration_s: float = defaults.DURATION_S
    freq_hz: float | None = None
    """None: :data:`kinematics.sim.defaults.CIRCLE_FREQ_HZ` for a circle, else ``SINE_FREQ_HZ``"""
    amplitude_deg: float = defaults.CHAIN_SINE_AMPLITUDE_DEG
    step_angle_deg: float = defaults.CHAIN_STEP_ANGLE_DEG
    stiffness_nm_per_rad: float | None = None
    """None: each joint's default (:meth:`ChainModel.default_stiffness`)"""
    radius_mm: float | None = None
    centre_mm: tuple[float, float, float] | None = None
    """a circle's centre, mm in the fabrication frame (None: the tip at the working configuration)"""
    points_mm: tuple[tuple[float, float, float], ...] = ()
    via_deg: tuple[tuple[float, ...], ...] = ()
    gravity: bool = True
    gravity_direction: tuple[float, float, float] = DEFAULT_GRAVITY_DIRECTION
    """in the fabrication frame (z out of the top face): (0, 0, -1) is the laminate lying top-up"""
    voltages_v: tuple[float, float] = defaults.OPEN_LOOP_VOLTAGES_V
    seed: int = 0
    feedback: str = "filter"
    """what the controllers see: each joint's estimate (filter) or the true angle (true)"""
    plant_substeps: int = 1
    dt_s: float = 1e-3
    trajectory_every: int = round(ROW_PERIOD_S / 1e-3)
    """control periods between ``trajectory.csv`` rows (10: every 10 ms)"""

    @property
    def row_period_s(self) -> float:
        return self.trajectory_every * self.dt_s

    @property
    def frequency_hz(self) -> float:
        if self.freq_hz is not None:
            return self.freq_hz
        return defaults.CIRCLE_FREQ_HZ if self.task == "circle" else defaults.SINE_FREQ_HZ


def make_trajectory(chain: Chain, model: ChainModel, job: ChainJob) -> ChainTrajectory:
    """The desired motion of ``job``, checked against what the pouches can hold (gravity on).
    Raises :class:`kinematics.sim.errors.TaskError` for a task the chain cannot do."""
    k = (np.full(chain.nq, job.stiffness_nm_per_rad) if job.stiffness_nm_per_rad is not None
         else model.default_stiffness())
    strength = model.strength(gravity_vector(job.gravity, job.gravity_direction))
    if job.task == "step":
        traj = step_task(chain, job.duration_s, job.dt_s, np.full(chain.nq, math.radians(job.step_angle_deg)), k)
    elif job.task == "sine":
        traj = sine_task(chain, job.duration_s, job.dt_s, np.full(chain.nq, math.radians(job.amplitude_deg)),
                         job.frequency_hz, k)
    elif job.task == "circle":
        radius = job.radius_mm * 1e-3 if job.radius_mm is not None else None
        centre = np.array(job.centre_mm) * 1e-3 if job.centre_mm is not None else None
        return circle_task(chain, job.duration_s, job.dt_s, radius, job.frequency_hz, k, strength, centre)
    elif job.task == "points":
        if not job.points_mm:
            raise TaskError("a points task needs points, 'x,y,z;x,y,z' (mm, in the fabrication frame)", "points_mm")
        return points_task(chain, job.duration_s, job.dt_s, np.array(job.points_mm) * 1e-3, k, strength)
    else:
        if not job.via_deg:
            raise TaskError("a via task needs via points, 'a,b,...;a,b,...' (one angle per joint, degrees, per via point)",
                            "via_deg")
        traj = via_task(chain, job.duration_s, job.dt_s, np.radians(np.array(job.via_deg, dtype=float)), k)
    if job.controller != "open-loop":
        parameter = {"step": "step_angle_deg", "sine": "amplitude_deg", "via": "via_deg"}[job.task]
        demand = path_demand(strength.model, model.actuators, traj.q_rad, traj.k_nm_per_rad, job.dt_s)
        check_feasible(chain, model.actuators, demand, traj.t_s, model.p_max_psi, traj.tracking, parameter)
    return traj


def sim_config(job: ChainJob) -> ChainSimConfig:
    """The simulator's settings for ``job``."""
    return ChainSimConfig(dt_s=job.dt_s, plant_substeps=job.plant_substeps, gravity=job.gravity,
                          gravity_direction=job.gravity_direction, controller=job.controller,  # type: ignore[arg-type]
                          estimator=job.estimator, voltages_v=job.voltages_v, seed=job.seed,  # type: ignore[arg-type]
                          feedback=job.feedback)  # type: ignore[arg-type]


def run_params(model: ChainModel, config: ChainSimConfig) -> dict[str, Any]:
    """Every physical parameter of the run, by docs/model.md symbol where there is one; per joint
    its pump-channels, sensors, estimator and inertia, with where each came from."""
    a = model.actuators
    inertia = np.diag(pin.crba(model.chain.model, model.chain.data(), model.chain.neutral()))
    joints = {}
    for i, name in enumerate(model.chain.joint_names):
        top, bottom = model.pumps[i]
        joints[name] = {
            "c_k0": float(a.c_k0_nm_per_rad_psi[i]), "c_k1": float(a.c_k1_nm_per_rad_psi[i]),
            "c_b0": float(a.c_b0_nms_per_rad_psi[i]), "c_b1": float(a.c_b1_nms_per_rad_psi[i]),
            "theta_min": float(a.theta_min_rad[i]), "theta_max": float(a.theta_max_rad[i]),
            "inertia_kg_m2": float(inertia[i]),
            "pump": {"top": pump_symbols(top), "bottom": pump_symbols(bottom)},
            "p_max_psi": float(model.p_max_psi[i]), "p_max_kpa": float(model.p_max_psi[i]) * KPA_PER_PSI,
            "sensors": model.sensors[i].as_symbols(),
            "estimator": model.estimators[i].as_symbols(),
            "sources": model.sources[name],
        }
    return {
        "units": {"pressure": "psi (the thesis's identified maps; kPa beside where a pressure is shown)", "angle": "rad",
                  "stiffness": "N m/rad", "torque": "N m", "length": "m", "mass": "kg",
                  "inertia": "kg m^2 about the joint axis at the flat configuration (the diagonal of pin.crba)",
                  "pump": "docs/model.md symbols (ohm, H, kg m^2, N m/A, V s/rad, N m s/rad, N s/m^5, m^5/N, psi/(N m)); "
                          "dc_gain psi/V, natural frequency rad/s",
                  "sensors": "V, V/rad, rad", "estimator": "V, V/rad, V^2, rad^2"},
        "joints": joints,
        "link_masses_kg": model.chain.link_masses_kg,
        "gravity_m_s2": gravity_vector(config.gravity, config.gravity_direction).tolist(),
        "hinge_passive_stiffness_nm_per_rad": PASSIVE_STIFFNESS_NM_PER_RAD,
        "hinge_passive_damping_nms_per_rad": PASSIVE_DAMPING_NMS_PER_RAD,
        "end_stop_stiffness_nm_per_rad": STOP_STIFFNESS_NM_PER_RAD,
        "end_stop_damping_nms_per_rad": STOP_DAMPING_NMS_PER_RAD,
        "control_rate_hz": 1.0 / config.dt_s,
        "plant_substeps": config.plant_substeps,
    }


def pump_symbols(pump: PumpChannelParams) -> dict[str, float]:
    """One pump-channel's parameters by docs/model.md symbol, its DC gain and its modes."""
    m = modes(pump)
    return {**pump.as_symbols(), "dc_gain_psi_per_v": dc_gain_psi_per_v(pump),
            "natural_frequency_rad_s": m.pump_natural_frequency_rad_s, "damping_ratio": m.pump_damping_ratio}


def animation_frames(run: ChainRun) -> np.ndarray:
    """The run's configurations at the viewer's frame rate."""
    stride = max(1, round(1.0 / (FPS * (run.t_s[1] - run.t_s[0])))) if run.t_s.size > 1 else 1
    return run.q_rad[::stride]


def run_chain_job(laminate: Laminate, job: ChainJob, out_dir: Path, write_html: bool = True) -> tuple[dict[str, Any], ChainRun]:
    """Simulate ``job`` on ``laminate``'s chain and write the outputs into ``out_dir``."""
    from kinematics.view.chain_plots import plot_joints, plot_pressures, plot_tip
    from kinematics.view.viewer import standalone_html

    model = chain_model(laminate, build_chain(laminate))
    chain = model.chain  # with the joints' identified inertias
    trajectory = make_trajectory(chain, model, job)
    config = sim_config(job)
    run = simulate_chain(model, trajectory, config)
    design = laminate.design.name
    title = f"{design}: {job.controller}, {trajectory.label}, gravity {'on' if job.gravity else 'off'}"
    outputs = [
        plot_joints(run, out_dir / "joints.png", title).name,
        plot_pressures(run, out_dir / "pressures.png", title).name,
        plot_tip(run, out_dir / "tip.png", title).name,
        write_run_csv(run, out_dir / TRAJECTORY_CSV, job.row_period_s).name,
    ]
    if write_html:
        page = standalone_html(laminate, chain, motion=animation_frames(run), path_m=trajectory.tip_m,
                               title=f"{design} - simulated {trajectory.label}")
        (out_dir / SIMULATION_HTML).write_text(page, encoding="utf-8")
        outputs.append(SIMULATION_HTML)
    placement = trajectory.placement
    payload = {
        "design": design,
        "task": job.task,
        "controller": job.controller,
        "estimator": job.estimator,
        "job": asdict(job),
        "placement": None if placement is None else {
            "centre_mm": (placement.centre_m * 1e3).tolist(), "working_configuration_rad": placement.q_work_rad.tolist(),
            "radius_mm": None if placement.radius_m is None else placement.radius_m * 1e3,
            "peak_load_ratio": placement.peak_load_ratio, "reason": placement.reason},
        "metrics": run.metrics(),
        "gains": run.gains,
        "params": run_params(model, config),
        "trajectory_csv": {"file": TRAJECTORY_CSV, "row_period_s": job.row_period_s},
        "outputs": outputs + ["metrics.json"],
        "warnings": chain_warnings(model, run),
    }
    (out_dir / "metrics.json").write_text(json.dumps(payload, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    return payload, run


def write_run_csv(run: ChainRun, path: Path, row_period_s: float = ROW_PERIOD_S) -> Path:
    """The run's ``trajectory.csv`` (:mod:`kinematics.jobs.trajectory_csv`), a row every ``row_period_s``."""
    columns: dict[str, np.ndarray] = {}
    for i, name in enumerate(run.joint_names):
        columns.update(joint_columns(name, run.q_rad[:, i], run.trajectory.q_rad[:, i], run.q_hat_rad[:, i],
                                     run.pressure_psi[:, :, i], run.voltage_v[:, :, i]))
    if run.trajectory.tip_m is not None:
        columns.update(tip_columns(run.tip_m, run.trajectory.tip_m))
    return write_trajectory_csv(path, run.t_s, columns, row_period_s)
