"""pydantic's validation errors as the design's located problems: the field path, the YAML line,
the message without pydantic's prefixes, and "did you mean" where a key or a choice is mistyped."""

from __future__ import annotations

from pydantic import ValidationError

from laminate.design.errors import LocatedProblems, Problem
from laminate.design.stack import Strict
from laminate.design.suggest import did_you_mean, keys_at, values_at
from laminate.design.yamlio import FieldPath, format_loc, line_of

# pydantic puts the chosen member of a union in the error location; these are not YAML keys.
_UNION_TAGS = {"str", "int", "float", "list", "dict", "tuple", "function-after", "function-before"}


def validation_problems(err: ValidationError, lines: dict[FieldPath, int],
                        model: type[Strict] | None = None) -> list[Problem]:
    """pydantic's errors as located problems: field path, YAML line, a message without pydantic's
    prefixes (also for other files validated the same way, e.g. ``laminate emulate --plant``).
    With the ``model`` validated, an unknown key or a value not among a field's choices says
    which allowed one is closest ("did you mean")."""
    problems = []
    errors = err.errors()
    for e in errors:
        loc = tuple(p for p in e["loc"] if not (isinstance(p, str) and ("[" in p or p in _UNION_TAGS)))
        if e["type"] == "too_short" and any(o is not e and o["loc"][: len(e["loc"])] == e["loc"] for o in errors):
            continue  # a sequence whose items failed also reports itself as empty
        message = e["msg"]
        cause = e.get("ctx", {}).get("error")
        if isinstance(cause, LocatedProblems):
            for text, sub in cause.problems:
                problems.append(Problem(text, field=format_loc(loc + sub), line=line_of(lines, loc + sub)))
            continue
        if e["type"] == "value_error" and cause is not None:
            message = str(cause)  # without pydantic's "Value error, " prefix
        elif e["type"] == "extra_forbidden":
            message = f"unknown key {loc[-1]!r}" if loc else "unknown key"
            if model is not None and loc:
                message += did_you_mean(loc[-1], keys_at(model, e["loc"][:-1]))
        elif e["type"] in ("literal_error", "enum") and model is not None:
            message += did_you_mean(e["input"], values_at(model, e["loc"]))
        elif e["type"] == "missing":
            message = "required field is missing"
        problems.append(Problem(message, field=format_loc(loc), line=line_of(lines, loc)))
    return problems
