"""The simulate panel: a chain simulation of the design as it is now, its metrics, its plots and
the motion for the page to play.

Every design runs the whole-chain simulator (:func:`kinematics.jobs.chain_job.run_chain_job`,
what ``laminate simulate`` runs for chains and tip tasks; a one-joint design is a chain of one),
into a temporary folder the plots are read back from; nothing is left on disk.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path
from typing import Any

from laminate.layout.layers.paths import Laminate

TASKS = ("step", "sine", "circle")
CONTROLLERS = ("model-based", "hierarchical", "open-loop")
DEFAULT_DURATION_S = 3.0
"""Shorter than ``laminate simulate``'s 8 s: the panel is for a quick look while editing."""
MAX_DURATION_S = 30.0
"""Longest run the panel starts (the command line goes to 600 s)."""
PLOTS = ("joints.png", "pressures.png", "tip.png")


class SimulationInputError(ValueError):
    """An option the panel cannot run; the message names it."""


def parse_options(options: dict[str, Any]) -> dict[str, Any]:
    """The panel's form -> keyword arguments of :class:`kinematics.jobs.chain_job.ChainJob`."""
    task = options.get("task", "step")
    controller = options.get("controller", "model-based")
    if task not in TASKS:
        raise SimulationInputError(f"task: one of {', '.join(TASKS)}, got {task!r}")
    if controller not in CONTROLLERS:
        raise SimulationInputError(f"controller: one of {', '.join(CONTROLLERS)}, got {controller!r}")
    try:
        duration = float(options.get("duration_s", DEFAULT_DURATION_S))
    except (TypeError, ValueError):
        raise SimulationInputError("duration_s: a number of seconds") from None
    if not (math.isfinite(duration) and 0.0 < duration <= MAX_DURATION_S):
        raise SimulationInputError(f"duration_s: in (0, {MAX_DURATION_S:g}] s, got {duration:g}")
    return {"task": task, "controller": controller, "duration_s": duration, "gravity": bool(options.get("gravity", True))}


def run_simulation(laminate: Laminate, options: dict[str, Any]) -> tuple[dict[str, Any], dict[str, tuple[str, bytes]]]:
    """Simulate ``laminate`` with the panel's ``options``: (the page's result: metrics, the
    motion's configurations at the viewer's frame rate, the plots' names; the plots by name).
    Raises :class:`SimulationInputError` or :class:`kinematics.sim.errors.TaskError`."""
    from kinematics.jobs.chain_job import ChainJob, animation_frames, run_chain_job
    from kinematics.view.viewer import FPS

    job = ChainJob(**parse_options(options))
    with tempfile.TemporaryDirectory(prefix="laminate-studio-") as folder:
        payload, run = run_chain_job(laminate, job, Path(folder), write_html=False)
        written = [Path(folder) / name for name in PLOTS]
        files = {f"sim-{path.name}": ("image/png", path.read_bytes()) for path in written if path.exists()}
    result = {
        "task": job.task, "controller": job.controller, "duration_s": job.duration_s, "gravity": job.gravity,
        "metrics": payload["metrics"], "placement": payload.get("placement"),
        "fps": FPS, "frames_rad": animation_frames(run).round(6).tolist(), "plots": sorted(files),
    }
    return result, files
