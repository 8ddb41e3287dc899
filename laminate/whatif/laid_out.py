"""The layout with its refusals explained: :func:`laminate.layout.build.build_laminate`, and where a
stage refuses for want of room, the what-ifs that say what would make room."""

from __future__ import annotations

from laminate.design.spec import Design
from laminate.layout.build import build_laminate
from laminate.layout.lanes.port_refusals import PortsRefused
from laminate.layout.layers.paths import Laminate
from laminate.whatif import ports


def laid_out(design: Design) -> Laminate:
    """Every layer's geometry for ``design``; a refusal names what would fix it. Raises
    :class:`~laminate.design.errors.DesignError`."""
    try:
        return build_laminate(design)
    except PortsRefused as refused:
        raise ports.with_fixes(refused) from None
