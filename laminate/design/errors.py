"""User-facing errors: each names the file, the field path and, where known, the YAML line."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Problem:
    """One thing wrong with a design, located as precisely as we can."""

    message: str
    field: str = ""
    line: int | None = None

    def render(self, file: str) -> str:
        where = file
        if self.line is not None:
            where += f":{self.line}"
        if self.field:
            where += f": {self.field}"
        return f"{where}: {self.message}"


class DesignError(Exception):
    """A design that cannot be built. Carries every problem found, not just the first."""

    def __init__(self, problems: list[Problem] | Problem, file: str = "<design>"):
        self.problems = [problems] if isinstance(problems, Problem) else list(problems)
        self.file = file
        super().__init__(self.render())

    def with_file(self, file: str) -> DesignError:
        return DesignError(self.problems, file)

    def render(self) -> str:
        return "\n".join(p.render(self.file) for p in self.problems)


class LocatedProblems(ValueError):
    """Cross-field problems of a spec model, each with the field path (relative to the model) it
    is about. Raised inside a pydantic validator; :func:`laminate.design.spec.design_from_data` turns
    each into a :class:`Problem` with its line."""

    def __init__(self, problems: list[tuple[str, tuple[str | int, ...]]]):
        self.problems = problems
        super().__init__("; ".join(message for message, _ in problems))


def round_up(value: float) -> float:
    """``value`` rounded up to 0.01 mm (what messages print), so adding it is always enough."""
    return math.ceil(value * 100.0 - 1e-9) / 100.0 if value > 0 else 0.0
