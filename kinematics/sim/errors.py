"""Tasks a simulated robot cannot do, said as data: which parameter, which value, what limit.

The library words these without command-line flags; ``laminate simulate`` maps each ``parameter``
to its flag (:mod:`laminate.app.cli.simulate`).
"""

from __future__ import annotations

import math

from laminate.joint_physics.units import KPA_PER_PSI


class TaskError(ValueError):
    """A task the robot cannot do. ``parameter`` names the task parameter at fault (the field of
    :class:`kinematics.jobs.chain_job.ChainJob` or :class:`kinematics.sim.joint_tasks.JointTask`,
    e.g. ``radius_mm``), ``value`` what it was, ``limit`` what it may be, ``index`` the sample of
    a path that failed, where there is one."""

    def __init__(self, message: str, parameter: str | None = None, value: object = None, limit: object = None,
                 index: int | None = None):
        super().__init__(message)
        self.parameter = parameter
        self.value = value
        self.limit = limit
        self.index = index


class InfeasiblePath(TaskError):
    """A path some joint's pouches cannot hold: at ``t_s`` joint ``joint`` needs ``needed_nm`` and
    its pouches give at most ``available_nm`` that way (both signed, N m), at the pumps' largest
    sustained pressure ``p_max_psi``."""

    def __init__(self, parameter: str | None, joint: str, t_s: float, angle_rad: float, needed_nm: float,
                 available_nm: float, p_max_psi: float, index: int | None = None, note: str = ""):
        way = "toward its top face" if needed_nm > 0 else "toward its bottom face"
        super().__init__(
            f"joint {joint!r} cannot follow the path: at t = {t_s:.3f} s, at {math.degrees(angle_rad):.1f} deg, it needs "
            f"{abs(needed_nm) * 1e3:.3g} N mm {way} (gravity and the path's dynamics) but its pouches give at most "
            f"{abs(available_nm) * 1e3:.3g} N mm there at {p_max_psi * KPA_PER_PSI:.3g} kPa ({p_max_psi:.3g} psi), "
            "the pumps' largest sustained pressure" + note,
            parameter, needed_nm, available_nm, index)
        self.joint = joint
        self.t_s = t_s
        self.angle_rad = angle_rad
        self.needed_nm = needed_nm
        self.available_nm = available_nm
        self.p_max_psi = p_max_psi
