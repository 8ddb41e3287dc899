"""Safe YAML loading that remembers the line of every key, so errors can point at it."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from laminate.errors import DesignError, Problem

FieldPath = tuple[str | int, ...]


class _DuplicateKey(Exception):
    def __init__(self, key: str, line: int, first: int, path: FieldPath):
        self.key, self.line, self.first, self.path = key, line, first, path


def _record_lines(node: yaml.Node, path: FieldPath, lines: dict[FieldPath, int]) -> None:
    lines.setdefault(path, node.start_mark.line + 1)
    if isinstance(node, yaml.MappingNode):
        seen: dict[str, int] = {}
        for key_node, value_node in node.value:
            if isinstance(key_node, yaml.ScalarNode):
                line = key_node.start_mark.line + 1
                if key_node.value in seen:  # PyYAML would silently keep the last one
                    raise _DuplicateKey(key_node.value, line, seen[key_node.value], path)
                seen[key_node.value] = line
                child = path + (key_node.value,)
                lines[child] = line
                _record_lines(value_node, child, lines)
    elif isinstance(node, yaml.SequenceNode):
        for index, item in enumerate(node.value):
            _record_lines(item, path + (index,), lines)


def load_yaml(path: Path) -> tuple[Any, dict[FieldPath, int]]:
    """Load one YAML document with the safe loader; return it and a map field path -> line."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise DesignError(Problem("file not found"), str(path)) from None
    except (OSError, UnicodeDecodeError) as err:
        raise DesignError(Problem(f"cannot read: {err}"), str(path)) from None
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            raise DesignError(Problem("the file is empty"), str(path))
        lines: dict[FieldPath, int] = {}
        _record_lines(node, (), lines)
        data = loader.construct_document(node)
    except _DuplicateKey as dup:
        problem = Problem(f"duplicate key {dup.key!r} (first given on line {dup.first})",
                          field=format_loc(dup.path + (dup.key,)), line=dup.line)
        raise DesignError(problem, str(path)) from None
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None) or getattr(err, "context_mark", None)
        problem = getattr(err, "problem", None) or str(err)
        line = mark.line + 1 if mark is not None else None
        raise DesignError(Problem(f"malformed YAML: {problem}", line=line), str(path)) from None
    finally:
        loader.dispose()
    return data, lines


def line_of(lines: dict[FieldPath, int], loc: FieldPath) -> int | None:
    """The line of the deepest prefix of ``loc`` found in the map (pydantic locs may carry
    union tags that are not YAML keys; those are skipped)."""
    best: int | None = lines.get(())
    path: FieldPath = ()
    for part in loc:
        candidate = path + (part,)
        if candidate in lines:
            path = candidate
            best = lines[candidate]
    return best


def format_loc(loc: FieldPath) -> str:
    """``('linkage', 'chain', 'links', 1, 'joint')`` -> ``linkage.chain.links[1].joint``."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out
