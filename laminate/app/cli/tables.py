"""What ``laminate check`` (and a refused ``build``) print: one line per joint and per rule, cut
to the terminal's width (or ``--width``; nothing cut when not to a terminal), or every word with
``--verbose``.

The numbers are those of ``laminate check --json``: the rule results' fields (rule, status, value,
limit, where, message) and the ``joints`` entries of :mod:`laminate.app.joint_report`.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any

from rich.cells import cell_len
from rich.console import Group, RenderableType
from rich.padding import Padding
from rich.table import Table
from rich.text import Text

if TYPE_CHECKING:
    from laminate.rules import RuleResult

STATUS_STYLE = {"pass": "green", "warn": "yellow", "fail": "bold red"}

BINDING_SHORT = {"stroke": "stroke", "collision": "collide", "fold_flat": "flat", "identified": "ident."}
"""How the compact joint table names the limit that binds each side."""


COLUMN_GAP = 2
"""Spaces between two columns of a compact table."""
MIN_FLEXIBLE_WIDTH = 8
"""A shortened column keeps at least this many characters (its ellipsis included)."""


def fitted_table(title: str, headers: Sequence[str], rows: Sequence[Sequence[str | Text]], flexible: Sequence[int],
                 width: int, right: Sequence[int] = ()) -> Table:
    """A borderless table of one line per row, ``width`` characters at most: when it is too wide the
    ``flexible`` columns (in that order) are shortened, their cells ending in an ellipsis."""
    widths = [max([cell_len(h) for h in header.splitlines()] + [cell_len(str(row[i])) for row in rows])
              for i, header in enumerate(headers)]
    excess = sum(widths) + COLUMN_GAP * (len(widths) - 1) - width
    for i in flexible:
        if excess <= 0:
            break
        cut = min(excess, max(widths[i] - MIN_FLEXIBLE_WIDTH, 0))
        widths[i] -= cut
        excess -= cut
    table = Table(title=title, title_justify="left", box=None, pad_edge=False, padding=(0, 1), show_edge=False,
                  header_style="bold")
    for i, header in enumerate(headers):
        table.add_column(header, justify="right" if i in right else "left", no_wrap=True, overflow="ellipsis",
                         width=widths[i])
    for row in rows:
        table.add_row(*row)
    return table


def _number(x: float | None) -> str:
    return "-" if x is None else f"{x:.3f}".rstrip("0").rstrip(".") if abs(x) < 1e6 else f"{x:.3g}"


def rules_table(results: Sequence[RuleResult], title: str, width: int = 80, verbose: bool = False) -> RenderableType:
    """Every rule: one line each (rule, status, value / limit, where, shortened to ``width``), or
    with ``verbose`` each rule's message and where in full beneath it."""
    if verbose:
        return _rules_verbose(results, title)
    rows: list[list[str | Text]] = [[r.rule, Text(r.status, style=STATUS_STYLE[r.status]),
                                      f"{_number(r.value)} / {_number(r.limit)}", r.where] for r in results]
    return fitted_table(f"{title} (value / limit: mm, mm² or a count)",
                        ("rule", "status", "value / limit", "where"), rows, flexible=(3, 0), width=width, right=(2,))


def _rules_verbose(results: Sequence[RuleResult], title: str) -> RenderableType:
    parts: list[RenderableType] = [Text(title, style="italic")]
    for r in results:
        head = Text.assemble((r.rule, "bold"), "  ", (r.status, STATUS_STYLE[r.status]),
                             f"  {_number(r.value)} / {_number(r.limit)}")
        parts.append(head)
        parts.append(Padding(Text(r.message), (0, 0, 0, 4), expand=False))  # no padding out to a pipe's width
        parts.append(Padding(Text(f"where: {r.where}", style="dim"), (0, 0, 0, 4), expand=False))
    return Group(*parts)


def _pair(a: str, b: str) -> str:
    return a if a == b else f"{a}/{b}"


def _joint_row(topology: dict[str, Any], entry: dict[str, Any]) -> list[str]:
    marks = {k: "*" if v == "identified" else "" for k, v in entry["sources"].items()}
    binding = _pair(BINDING_SHORT.get(entry["binding_min"], entry["binding_min"]),
                    BINDING_SHORT.get(entry["binding_max"], entry["binding_max"]))
    weakest = {key: min(entry[key]["top"], entry[key]["bottom"]) for key in ("blocked_torque_nmm", "peak_torque_nmm")}
    pumps = f"{entry['torque_pressure_kpa']:.3g}/" if entry["torque_pressure"] != "rating" else "-/"
    return [
        entry["name"],
        f"{topology['parent']}→{topology['child']}",
        f"{topology['chord_mm']:.1f}",
        f"{entry['theta_min_deg']:+.1f}/{entry['theta_max_deg']:+.1f}",
        binding,
        _pair(f"{entry['c0']:.3g}{marks['c0']}", f"{entry['c1']:.3g}{marks['c1']}"),
        f"{weakest['blocked_torque_nmm']:.3g}/{weakest['peak_torque_nmm']:.3g}",
        f"{pumps}{entry['rated_pressure_kpa']:g}",
    ]


def joints_compact(topology: Iterable[dict[str, Any]], entries: Sequence[dict[str, Any]], title: str,
                   width: int = 80) -> Table:
    """One line per joint: its links, chord, angle range and what limits it, pressure-to-stiffness
    c0/c1 (``*`` identified), and the weaker pouch's blocked / peak torque at the pressure its pumps
    sustain (at the rating where none is known), that pressure and the rating beside it."""
    by_name = {t["joint"]: t for t in topology}
    headers = ("joint", "links", "chord\nmm", "θ min/max\n°", "limit", "c0/c1 N m\n/(rad psi)",
               "torque N mm\nweaker pouch\nblocked/peak", "at kPa\npumps/\nrating")
    rows = [_joint_row(by_name[entry["name"]], entry) for entry in entries]
    return fitted_table(f"{title} (pouch model, docs/model.md §6)", headers, rows,
                        flexible=(1, 0, 4), width=width, right=(2, 3, 5, 6, 7))


def topology_table(topology: Iterable[dict[str, Any]], title: str) -> Table:
    """The linkage: each joint's parent and child links and its chord (``--verbose``)."""
    table = Table(title=title)
    for column in ("joint", "parent", "child", "chord (mm)"):
        table.add_column(column, overflow="fold")
    for joint in topology:
        table.add_row(joint["joint"], joint["parent"], joint["child"], f"{joint['chord_mm']:.2f}")
    return table
