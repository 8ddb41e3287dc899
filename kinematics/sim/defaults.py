"""The defaults of ``laminate simulate``, defined once: the library's tasks and the command line
both read them (this module imports nothing, so the command line's start-up stays fast).

Units in the names; degrees where the command line takes degrees.
"""

from __future__ import annotations

# The control period, s (1 kHz), which is also the chain's plant step unless --plant-substeps.
CONTROL_PERIOD_S = 1e-3
# Simulated time of a task, s (a tip task adds its lead-in). 8 s holds two periods of the default
# 0.25 Hz circle and eight of a 1 Hz sine.
DURATION_S = 8.0
# Open-loop pump voltages (top, bottom), V: both pumps at 5 V hold 1 psi in each pouch of the
# Table 2 pump (0.2 psi/V), a stiff joint near mid-range.
OPEN_LOOP_VOLTAGES_V = (5.0, 5.0)
# Joint sine frequency and tip circle frequency, Hz.
SINE_FREQ_HZ = 1.0
CIRCLE_FREQ_HZ = 0.25
# Single joint (thesis chapters 2-5): the step of Fig. 12a (pi/3 rad), a 30 deg sine (Table 3's
# amplitude is not given: **assumption**, see kinematics.sim.joint_tasks), 1 N m/rad (thesis 5.4).
JOINT_STEP_ANGLE_DEG = 60.0
JOINT_SINE_AMPLITUDE_DEG = 30.0
JOINT_STIFFNESS_NM_PER_RAD = 1.0
# Chain: each joint's step and sine amplitude, degrees, well inside the +-89 deg the pouch geometry
# allows, so the controllers are not asked for the impossible.
CHAIN_STEP_ANGLE_DEG = 20.0
CHAIN_SINE_AMPLITUDE_DEG = 15.0
