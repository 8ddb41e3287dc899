"""The layout with its refusals explained: :func:`laminate.layout.build.build_laminate`, and where a
stage refuses for want of room, the what-ifs that say what would make room."""

from __future__ import annotations

from laminate.design.spec import Design
from laminate.layout.build import build_laminate
from laminate.layout.lanes.port_refusals import PortsRefused
from laminate.layout.lanes.shortfalls import LayoutError
from laminate.layout.layers.paths import Laminate
from laminate.whatif import ports, shortfall


def laid_out(design: Design) -> Laminate:
    """Every layer's geometry for ``design``; a refusal names what would fix it. Raises
    :class:`~laminate.design.errors.DesignError`: a
    :class:`~laminate.layout.lanes.shortfalls.LayoutError` with a fix on every joint and link
    too small (:func:`laminate.whatif.shortfall.explained`), or the ports' refusal naming the
    other settings that would hold them (:func:`laminate.whatif.ports.with_fixes`)."""
    try:
        return build_laminate(design)
    except LayoutError as error:
        raise shortfall.explained(design, error) from None
    except PortsRefused as refused:
        raise ports.with_fixes(refused) from None
