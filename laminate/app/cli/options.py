"""Option help shared by several commands (plain strings: importing this module costs nothing)."""

from __future__ import annotations


def output_help(kind: str, default: str) -> str:
    """``-o/--output`` of a command that writes a folder of ``kind``."""
    return f"output folder: new, empty, or a previous {kind} to replace (default {default})"


FORCE_HELP = ("write into a non-empty folder beside what is there: adds this run's files, never deletes or "
              "overwrites a file laminate did not write")

WIDTH_HELP = ("lay the report out N columns wide, shortening long cells (default: the terminal's width; to a "
              "pipe or a file, as wide as its tables: nothing cut)")
