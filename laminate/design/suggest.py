""""Did you mean" for a mistyped key, enum value, name or option: the closest of the allowed words
(:func:`difflib.get_close_matches`), and the allowed words at a place of a pydantic model, read
from its type annotations (fields of a model, ``Literal`` values, enum members)."""

from __future__ import annotations

import difflib
import enum
import types
from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Annotated, Any, Literal, Union, get_args, get_origin

if TYPE_CHECKING:  # the command line imports this module: no pydantic for `laminate --help`
    from pydantic import BaseModel

SIMILARITY_CUTOFF = 0.6
"""The least :class:`difflib.SequenceMatcher` ratio of a suggestion (difflib's own default):
``widht_mm`` -> ``width_mm`` is 0.88, ``cirle`` -> ``circle`` 0.91, an unrelated word well below."""


def did_you_mean(word: object, choices: Iterable[object]) -> str:
    """`` (did you mean 'x'?)`` with the closest of ``choices`` to ``word``, or ``""`` when none
    is close (or ``word`` is not a string: a number given for a name has no near miss)."""
    if not isinstance(word, str):
        return ""
    words = {str(c): c for c in choices}
    close = difflib.get_close_matches(word, list(words), n=1, cutoff=SIMILARITY_CUTOFF)
    return f" (did you mean {words[close[0]]!r}?)" if close and close[0] != word else ""


def _members(annotation: Any) -> list[Any]:
    """The types ``annotation`` admits: unions and Optional split, Annotated unwrapped."""
    origin = get_origin(annotation)
    if origin is Annotated:
        return _members(get_args(annotation)[0])
    if origin is Union or origin is types.UnionType:
        return [m for arg in get_args(annotation) for m in _members(arg)]
    return [annotation]


def _is_model(annotation: Any) -> bool:
    """A pydantic model class (told by its ``model_fields``, without importing pydantic)."""
    return isinstance(annotation, type) and isinstance(getattr(annotation, "model_fields", None), dict)


def _inside(annotation: Any, part: str | int) -> list[Any]:
    """The types one step into ``annotation`` along a location part (a key or an index)."""
    if _is_model(annotation):
        field = annotation.model_fields.get(part) if isinstance(part, str) else None
        return [] if field is None else _members(field.annotation)
    origin, args = get_origin(annotation), get_args(annotation)
    if isinstance(part, int) and origin is tuple and args:
        item = args[0] if len(args) == 2 and args[1] is Ellipsis else args[part] if part < len(args) else None
        return [] if item is None else _members(item)
    if isinstance(part, int) and isinstance(origin, type) and issubclass(origin, Sequence) and args:
        return _members(args[0])
    if isinstance(origin, type) and issubclass(origin, Mapping) and len(args) == 2:
        return _members(args[1])
    return []


def types_at(model: type[BaseModel], loc: Sequence[str | int]) -> list[Any]:
    """The types a value at pydantic's error location ``loc`` in ``model`` may have. A part that
    is no key of any candidate is a union tag pydantic adds (a member's class name, or a
    ``function-after[...]``): it selects the member of that name, if one is, and is skipped."""
    current: list[Any] = [model]
    for part in loc:
        inner = [t for c in current for t in _inside(c, part)]
        if inner:
            current = inner
        else:
            named = [c for c in current if getattr(c, "__name__", None) == part]
            current = named or current
    return current


def keys_at(model: type[BaseModel], loc: Sequence[str | int]) -> list[str]:
    """The keys a mapping at ``loc`` may hold (the fields of the models it may be)."""
    return [name for t in types_at(model, loc) if _is_model(t) for name in t.model_fields]


def values_of(annotation: Any) -> list[Any]:
    """The values an annotation admits where it is a ``Literal`` or an enum (or a union of them)."""
    out: list[Any] = []
    for t in _members(annotation):
        if get_origin(t) is Literal:
            out += get_args(t)
        elif isinstance(t, type) and issubclass(t, enum.Enum):
            out += [m.value for m in t]
    return out


def values_at(model: type[BaseModel], loc: Sequence[str | int]) -> list[Any]:
    """The values a field at ``loc`` may take where it is a ``Literal`` or an enum."""
    return [v for t in types_at(model, loc) for v in values_of(t)]
