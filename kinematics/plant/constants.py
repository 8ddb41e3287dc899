"""The plant's plain values and the one step of a design's identified inertia, with no compiled
code: the build reads them to write the robot files (``robot.urdf``, ``robot.xml``) without
loading numba or scipy, and the simulators read the same names (re-exported where they were
defined: :mod:`kinematics.plant.pouch`, :mod:`kinematics.plant.chain_dynamics`,
:mod:`kinematics.plant.pump`, :mod:`kinematics.sim.design_plant`). SI; pressures psi.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin

from kinematics.robot.chain import Chain

# Eq (7): least-squares voltage-to-pressure map fitted on the thesis hardware, psi per volt.
THESIS_A_P_PSI_PER_V: tuple[tuple[float, float], tuple[float, float]] = ((0.2, 0.04), (0.04, 0.4))
V_MAX_V = 12.0  # 12 V supply (thesis 2.2, 5.2)

# End stops. The links collide at the joint's angle limits; both simulators model that as a stiff
# spring-damper acting only beyond a limit and resting on it. These are the values of the chain
# simulator's gram-scale links (kinematics.plant.chain_dynamics).
STOP_STIFFNESS_NM_PER_RAD = 0.5
STOP_DAMPING_NMS_PER_RAD = 1e-4

STANDARD_GRAVITY_M_S2 = 9.80665
# The fabrication frame has z out of the top face; by default the laminate lies flat, top up.
DEFAULT_GRAVITY_DIRECTION = (0.0, 0.0, -1.0)
# The TPU film hinge on its own: E ~ 20 MPa, two 90 um films 1 mm long over a ~30 mm chord give
# E t^3 w / (12 L) ~ 4e-5 N m/rad each; 1e-4 N m/rad is that order. Its damping is a guess that
# lets a chain at zero pressure come to rest in a few seconds instead of swinging forever.
PASSIVE_STIFFNESS_NM_PER_RAD = 1e-4
PASSIVE_DAMPING_NMS_PER_RAD = 2e-6


def gravity_vector(enabled: bool, direction: tuple[float, float, float] = DEFAULT_GRAVITY_DIRECTION) -> np.ndarray:
    """Gravity in the fabrication frame, m/s^2 (zero when disabled)."""
    d = np.asarray(direction, dtype=float)
    norm = float(np.linalg.norm(d))
    if norm == 0.0:
        raise ValueError("gravity direction must be non-zero")
    return (STANDARD_GRAVITY_M_S2 / norm) * d if enabled else np.zeros(3)


def with_identified_inertia(chain: Chain, inertia_kg_m2: dict[int, float]) -> tuple[Chain, dict[int, str]]:
    """``chain`` with joint ``i``'s inertia about its axis at the flat configuration (``M_ii`` of
    ``pin.crba``) equal to ``inertia_kg_m2[i]`` where given; and each given joint's source.

    What an identified inertia adds to the layers is the joint's **armature** (``model.armature``,
    kg m^2): a constant added to ``M_ii`` alone, which ``pin.crba``, ``pin.aba`` and ``pin.rnea``
    all include and which MuJoCo's joint ``armature`` is (the exported ``robot.xml`` carries it).
    The links keep their masses, so the chain's weight and every coupling term are the layers';
    one joint's armature leaves every other ``M_jj`` as it was. A value below what the layers
    beyond the joint already give about its axis would be a negative armature: that joint keeps
    the layers' inertia, and its source says so."""
    model = chain.model.copy()
    layers = np.diag(pin.crba(model, model.createData(), chain.neutral())).copy()
    sources: dict[int, str] = {}
    for i, wanted in sorted(inertia_kg_m2.items()):
        if wanted < layers[i]:
            sources[i] = (f"layers: the identified {wanted:.3g} kg m^2 is less than the links beyond the joint "
                          f"give about its axis ({layers[i]:.3g} kg m^2)")
            continue
        model.armature[i] = wanted - layers[i]
        sources[i] = "identified"
    if "identified" not in sources.values():
        return chain, sources
    return replace(chain, model=model, _scratch={}), sources
