"""Safe YAML loading that remembers the line of every key, so errors can point at it.

Reading the file is checked first (:func:`read_design_text`): a missing file, a folder, a broken
or looping symbolic link, an unreadable, binary, non-UTF-8, empty or oversized file is a
:class:`~laminate.design.errors.DesignError` of one line naming the file and the problem.
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path
from typing import Any

import yaml

from laminate.design.errors import DesignError, Problem

FieldPath = tuple[str | int, ...]

MAX_DESIGN_BYTES = 4_000_000
"""Largest design file read, bytes (4 MB). A generated 100-joint chain is about 30 kB, so a file
near this size is not a design (a log, an image, a data dump) and is refused before it is read."""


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


def _megabytes(n: int) -> str:
    return f"{n / 1e6:.3g} MB"


def _unreachable(path: Path, err: OSError) -> str:
    """Why ``path`` cannot be opened at all (stat failed)."""
    if err.errno == errno.ELOOP:
        return "is a symbolic link loop"
    if err.errno in (errno.ENOENT, errno.ENOTDIR):
        if path.is_symlink():
            return f"is a broken symbolic link (to {os.readlink(path)})"
        return "file not found"
    if err.errno == errno.EACCES:
        return "permission denied (cannot reach the file)"
    return f"cannot read: {err.strerror or err}"


def read_design_text(path: Path, max_bytes: int = MAX_DESIGN_BYTES) -> str:
    """The text of a design file, UTF-8 (a byte-order mark is allowed). Anything that is not a
    readable text file of at most ``max_bytes`` is a :class:`DesignError` naming the problem."""
    def refuse(message: str, line: int | None = None) -> DesignError:
        return DesignError(Problem(message, line=line), str(path))

    try:
        info = path.stat()
    except OSError as err:
        raise refuse(_unreachable(path, err)) from None
    if stat.S_ISDIR(info.st_mode):
        raise refuse("is a folder, not a design file")
    if not stat.S_ISREG(info.st_mode):
        raise refuse("is not a regular file (a device, pipe or socket), not a design file")
    limit = f"a design file is at most {_megabytes(max_bytes)}"
    if info.st_size > max_bytes:
        raise refuse(f"is {_megabytes(info.st_size)}, too large: {limit}")
    try:
        with path.open("rb") as f:
            data = f.read(max_bytes + 1)
    except PermissionError:
        raise refuse("permission denied (cannot read the file)") from None
    except OSError as err:
        raise refuse(f"cannot read: {err.strerror or err}") from None
    if len(data) > max_bytes:
        raise refuse(f"is larger than {_megabytes(max_bytes)}: {limit}")
    if b"\x00" in data:
        raise refuse("is a binary file (it holds NUL bytes), not YAML text", line=data[: data.index(b"\x00")].count(b"\n") + 1)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = data[: err.start].count(b"\n") + 1
        raise refuse(f"is not UTF-8 text (byte 0x{data[err.start]:02x}); save it as UTF-8", line=line) from None


def load_yaml(path: Path) -> tuple[Any, dict[FieldPath, int]]:
    """Load one YAML document with the safe loader; return it and a map field path -> line."""
    path = Path(path)
    text = read_design_text(path)
    try:
        loader = yaml.SafeLoader(text)
    except yaml.reader.ReaderError as err:  # a control character PyYAML refuses
        line = text[: err.position].count("\n") + 1
        raise DesignError(Problem(f"malformed YAML: unacceptable character #x{err.character:04x} "
                                  "(a control character; is this a text file?)", line=line), str(path)) from None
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
        what = getattr(err, "problem", None) or str(err)
        at_line = mark.line + 1 if mark is not None else None
        raise DesignError(Problem(f"malformed YAML: {what}", line=at_line), str(path)) from None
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
