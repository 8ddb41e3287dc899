"""The snap tolerances the linkage's modules share, and a joint's axis line as either input form
gives it."""

from __future__ import annotations

from dataclasses import dataclass

from laminate.design.spec import JointBase
from laminate.layout.base.frames import Vec

# Snap tolerances. The outline's vertices are put on this grid, mm: far below any laser's
# resolution, far above float round-off on parts under a metre.
SNAP_GRID_MM = 1e-9
# Pieces of a chord along an axis closer than this are one chord, and a point this close to a
# piece is on it, mm.
SNAP_MM = 1e-7
# Area below which a piece left by the gaps counts as float noise, not a link, mm^2.
AREA_TOLERANCE_MM2 = 1e-6


@dataclass(frozen=True)
class AxisInput:
    """A joint's axis line: a point it passes through and its unit direction, mm, and where
    the joint is in the file."""

    spec: JointBase
    loc: tuple
    through: Vec
    direction: Vec
