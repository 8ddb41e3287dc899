"""Field types shared by the design file's models: names and points in the fabrication plane."""

from __future__ import annotations

Name = str
NAME_PATTERN = r"^[A-Za-z][A-Za-z0-9_\-]*$"
Point = tuple[float, float]
