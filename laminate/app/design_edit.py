"""Patch a design file's ``identified:`` blocks in place, keeping its comments and layout
(ruamel.yaml's round trip). Used by ``laminate identify --write``; :func:`patched_fields` writes
any fields (the fixes ``laminate check`` proposes).

The patched text is validated as a design before it replaces the file (atomically), so a write
that would make the design invalid changes nothing.
"""

from __future__ import annotations

import io
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from ruamel.yaml import YAML
from ruamel.yaml.comments import CommentedMap, CommentedSeq
from ruamel.yaml.util import load_yaml_guess_indent

from laminate.design.errors import DesignError, Problem
from laminate.design.spec import Design, design_from_data
from laminate.design.yamlio import FieldPath, load_yaml

SIGNIFICANT_DIGITS = 4


def _rounded(value: Any) -> Any:
    if isinstance(value, float):
        return float(f"{value:.{SIGNIFICANT_DIGITS}g}")
    if isinstance(value, (list, tuple)):
        seq = CommentedSeq(_rounded(v) for v in value)
        seq.fa.set_flow_style()  # a matrix on one line, as a person writes it
        return seq
    return value


def _last_leaf(node: CommentedMap) -> tuple[CommentedMap, Any] | None:
    """The map and key of the last line of ``node``'s block."""
    while len(node):
        key = list(node)[-1]
        if isinstance(node[key], CommentedMap) and len(node[key]):
            node = node[key]
        else:
            return node, key
    return None


def _take_trailing(node: CommentedMap) -> Any:
    """Remove and return the comment after ``node``'s last line (ruamel keeps a comment block
    between two keys on the line before it, so a key added at the end would land below it)."""
    leaf = _last_leaf(node)
    if leaf is None:
        return None
    items = leaf[0].ca.items.get(leaf[1])
    if not items or len(items) < 3 or items[2] is None:
        return None
    comment, items[2] = items[2], None
    return comment


def _put_trailing(node: CommentedMap, comment: Any) -> None:
    leaf = _last_leaf(node)
    if leaf is not None and comment is not None:
        items = leaf[0].ca.items.setdefault(leaf[1], [None, None, None, None])
        items[2] = comment


def _merge(target: CommentedMap, values: dict[str, Any]) -> None:
    for key, value in values.items():
        comment = _take_trailing(target) if key not in target else None
        if isinstance(value, dict):
            child = target.get(key)
            if not isinstance(child, CommentedMap):
                child = CommentedMap()
                target[key] = child
            _merge(child, value)
        else:
            target[key] = _rounded(value)
        _put_trailing(target, comment)


def _refuse_shared_blocks(design: Design, names: list[str]) -> None:
    """Copies of one branch (``mirror``, ``repeat``) share its joints' blocks in the file: values
    identified for one copy would be written for every copy."""
    for name in names:
        field = design.joint_field(name)
        sharing = [j.name for j in design.joints if j.name != name and design.joint_field(j.name) == field]
        if sharing:
            raise design.error(f"joint {name!r} is a copy of one branch with {', '.join(map(repr, sharing))} (mirror or "
                               "repeat), which share its joint's block in the file; write the copies as branches of "
                               "their own to keep identified values for each", field)


def patched_text(design: Design, text: str, values: dict[str, dict[str, Any]]) -> str:
    """``text`` (the design's file) with ``values`` ({joint: {identified key: value, sensors: {...},
    pump: {...}}}) written into each joint's ``identified:`` block."""
    editor = _editor(text)
    document = editor.load(text)
    _refuse_shared_blocks(design, list(values))
    for name, fields in values.items():
        node = document
        for part in design.joint_field(name):
            node = node[part]
        _merge(node, {"identified": fields})
    out = io.StringIO()
    editor.dump(document, out)
    return out.getvalue()


def _editor(text: str) -> YAML:
    """ruamel's round-trip editor set to ``text``'s indentation."""
    _, indent, sequence_offset = load_yaml_guess_indent(text)
    # ruamel's round-trip loader builds only YAML's own types (with their comments): it is safe
    editor = YAML(typ="rt")
    editor.preserve_quotes = True
    editor.width = 4096
    editor.indent(mapping=2, sequence=indent or 2, offset=sequence_offset or 0)
    return editor


def patched_fields(text: str, changes: Iterable[tuple[FieldPath, Any]]) -> str:
    """``text`` (a design file) with each value written at its field path (a fix of
    :mod:`laminate.whatif.shortfall`: ``(("linkage", "chain", "links", 2, "width_mm"), 31.5)``), the
    last key added where it is missing; comments and layout kept."""
    editor = _editor(text)
    document = editor.load(text)
    for path, value in changes:
        node = document
        for part in path[:-1]:
            node = node[part]
        if isinstance(value, (list, tuple)):
            seq = CommentedSeq(value)
            seq.fa.set_flow_style()
            node[path[-1]] = seq
        else:
            node[path[-1]] = value
    out = io.StringIO()
    editor.dump(document, out)
    return out.getvalue()


def write_identified(design: Design, values: dict[str, dict[str, Any]]) -> Path:
    """Patch ``design``'s own file; raises DesignError (and leaves the file as it was) if the
    result is not a valid design."""
    path = Path(design.source_file)
    text = path.read_text(encoding="utf-8")
    new = patched_text(design, text, values)
    tmp = path.with_name(f".{path.name}.laminate-tmp")
    try:
        tmp.write_text(new, encoding="utf-8")
        data, lines = load_yaml(tmp)
        try:
            design_from_data(data, str(path), lines)
        except DesignError as err:
            raise DesignError([Problem(f"identify --write would make the design invalid, not written: {p.message}", p.field,
                                       p.line) for p in err.problems], str(path)) from None
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path
