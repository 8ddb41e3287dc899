"""Design-rule check: is the laminate's geometry something the laser and the films can make?

``run_rules(laminate)`` measures every rule on the nominal geometry (what the part is meant to
be, before kerf compensation) and returns one :class:`RuleResult` per rule: the worst measured
value over every layer and feature, its limit, where it is, and a marker for each violation.
Limits come from each layer's material (``Material.rules`` in the stack), except where a rule
says otherwise. The geometry builder already refuses designs that make no geometry at all;
these rules judge geometry that exists but may not be manufacturable.

A value below its limit (above, for rules whose limit is a most) fails; a value within
``WARN_FRACTION`` of a non-zero limit warns. :mod:`laminate.rules.checks` holds the machinery
and the rules of cuts, placement and connection; :mod:`laminate.rules.welds` the weld-aware rules
of the pouch films; :mod:`laminate.rules.ports` the rules of the ports (mouths and barbs).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

from laminate.layout.layers.paths import Laminate
from laminate.rules import checks, ports, welds
from laminate.rules.checks import RULES, WARN_FRACTION, RuleResult, _Context
from laminate.rules.widths import narrowest_widths

__all__ = ["RULES", "WARN_FRACTION", "RuleResult", "failures", "narrowest_widths", "run_rules"]

_CHECKS: tuple[Callable[[_Context], RuleResult], ...] = (
    checks._min_cut_feature,
    checks._min_web,
    welds.min_bond,
    welds.min_channel_width,
    welds.channel_clearance,
    welds.release_clearance,
    welds.seal_lines,
    checks._hole_edge,
    checks._pouch_within_link,
    checks._sensor_in_joint,
    checks._bridges,
    checks._adhesive,
    checks._alignment,
    checks._connected,
    ports.mouth_width,
    ports.port_separation,
    ports.barb_land,
    ports.plies_free,
)
assert len(_CHECKS) == len(RULES)


def run_rules(laminate: Laminate) -> tuple[RuleResult, ...]:
    """Every rule of :data:`RULES`, in that order. Measured anew on each call: a build asks once,
    through its context (:class:`laminate.app.pipeline.BuildContext`)."""
    ctx = _Context(laminate)
    return tuple(check(ctx) for check in _CHECKS)


def failures(results: Iterable[RuleResult]) -> list[RuleResult]:
    return [r for r in results if r.status == "fail"]
