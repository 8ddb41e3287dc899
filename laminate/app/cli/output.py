"""Output folders that never destroy a user's files.

A command that writes a folder (``build``, ``simulate``, ``reproduce``) writes into ``-o DIR``
only when ``DIR``

- does not exist (it is created, with any missing parents),
- is an empty folder, or
- holds a previous laminate output *of the same kind* and nothing else: its ``manifest.json``
  names the kind and the sha256 of every file that run wrote, and every entry in the folder is
  one of those files, unchanged. The previous output is replaced.

Anything else is refused before any work is done (exit 2), naming a few of the entries found.

``--force`` writes *beside* what is there. It adds the files this run writes and removes the files
a previous output of the same kind wrote that are unchanged and not written again; it never
deletes or overwrites anything else: a file laminate did not write, or one changed since it did,
that has a name this run writes is an error (exit 2) even with ``--force``. A folder holding
another kind of laminate output is refused even with ``--force`` (both kinds write
``manifest.json``).

Files are written into a staging folder *inside* ``DIR`` (``.laminate-staging-*/output/``), so every move
into place is a rename on the same filesystem, whatever filesystem ``DIR`` is on, and nothing is
ever put beside ``DIR``. On any error or Ctrl-C the staging folder is removed, and so is ``DIR``
itself (and any parent) if this run created it. Each file is moved into place atomically, the
manifest last.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from laminate.app.cli.common import fail

Kind = Literal["build", "simulation", "reproduction", "bench", "identification", "synthesis"]

MANIFEST_NAME = "manifest.json"
"""The manifest every output folder carries (``export.manifest`` writes the build's)."""

STAGING_PREFIX = ".laminate-staging-"
STAGING_MARKER = ".laminate-staging"
"""A file in every staging folder: a leftover one (the process was killed) is recognised by it."""

LISTED_ENTRIES = 5
"""How many of a folder's entries a refusal names."""


@dataclass
class _Contents:
    """What a folder holds, as far as the output's kind is concerned (POSIX paths relative to it)."""

    found_kind: str | None = None
    """the kind of laminate output its manifest names, if any"""
    ours: set[str] = field(default_factory=set)
    """files a previous output of this kind wrote, unchanged (its manifest among them)"""
    foreign: dict[str, str] = field(default_factory=dict)
    """entry -> why it is not ours ("" not written by laminate, or a reason)"""
    leftovers: list[Path] = field(default_factory=list)
    """staging folders of a killed run"""


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _manifest_kind(document: Any) -> str | None:
    """The kind of laminate output a manifest describes (``None``: not a laminate manifest).
    Builds written before manifests named their kind are builds."""
    if not isinstance(document, dict) or not str(document.get("generator", "")).startswith("laminate"):
        return None
    if not isinstance(document.get("files"), dict):
        return None
    kind = document.get("kind")
    if kind is None and "design_sha256" in document:
        return "build"
    return kind if isinstance(kind, str) else None


def _read_manifest(folder: Path) -> tuple[str | None, dict[str, str]]:
    path = folder / MANIFEST_NAME
    if path.is_symlink() or not path.is_file():
        return None, {}
    try:
        document = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None, {}
    kind = _manifest_kind(document)
    return kind, (document["files"] if kind is not None else {})


def _is_leftover_staging(path: Path) -> bool:
    return path.name.startswith(STAGING_PREFIX) and (path / STAGING_MARKER).is_file() and not path.is_symlink()


def _scan(folder: Path, kind: Kind, skip: Path | None = None) -> _Contents:
    """Sort every entry under ``folder`` into ours and foreign (symbolic links are never followed)."""
    found_kind, listed = _read_manifest(folder)
    contents = _Contents(found_kind=found_kind)
    same = found_kind == kind
    for root, dirs, files in os.walk(folder):
        base = Path(root)
        for name in list(dirs):
            path = base / name
            if path == skip:
                dirs.remove(name)
            elif base == folder and _is_leftover_staging(path):
                contents.leftovers.append(path)
                dirs.remove(name)
            elif path.is_symlink():
                contents.foreign[path.relative_to(folder).as_posix()] = "a symbolic link"
                dirs.remove(name)
            elif not any(path.iterdir()):
                contents.foreign[path.relative_to(folder).as_posix() + "/"] = ""
        for name in files:
            path = base / name
            rel = path.relative_to(folder).as_posix()
            if same and rel == MANIFEST_NAME:
                contents.ours.add(rel)
            elif same and rel in listed and not path.is_symlink() and path.is_file():
                if _sha256(path) == listed[rel]:
                    contents.ours.add(rel)
                else:
                    contents.foreign[rel] = "changed since laminate wrote it"
            else:
                contents.foreign[rel] = ""
    return contents


def _describe(entries: dict[str, str], folder: Path) -> str:
    """A few entries, top level first: ``thesis.tex, figs/ (2 files), ... and 3 more``."""
    tops: dict[str, list[str]] = {}
    for rel in sorted(entries):
        top = rel.rstrip("/").split("/")[0]
        path = folder / top
        tops.setdefault(top + ("/" if path.is_dir() and not path.is_symlink() else ""), []).append(rel)
    names = []
    for top, rels in list(tops.items())[:LISTED_ENTRIES]:
        reasons = {entries[r] for r in rels} - {""}
        note = f" ({', '.join(sorted(reasons))})" if reasons else ""
        if top.endswith("/") and not note:
            count = sum(1 for p in (folder / top).rglob("*") if not p.is_dir())
            note = f" ({count} file{'s' if count != 1 else ''})" if count else " (empty)"
        names.append(top + note)
    more = len(tops) - LISTED_ENTRIES
    return ", ".join(names) + (f" and {more} more" if more > 0 else "")


def _broken_link(path: Path) -> str | None:
    """Why ``path`` is a symbolic link that leads nowhere, or None."""
    if not path.is_symlink():
        return None
    try:
        path.stat()
    except OSError as err:
        if err.errno == errno.ELOOP:
            return "is a symbolic link loop"
        return f"is a broken symbolic link (to {os.readlink(path)})"
    return None


def _make_folder(folder: Path, shown: str) -> list[Path]:
    """Create ``folder`` and its missing parents; return those created, outermost first."""
    missing = []
    probe = folder
    while not probe.exists() and not probe.is_symlink():
        missing.append(probe)
        probe = probe.parent
    created: list[Path] = []
    for path in reversed(missing):
        try:
            path.mkdir()
        except FileExistsError:
            if path.is_dir():
                continue  # another run made it meanwhile (parallel builds under one parent): not ours
            _remove_empty(created)
            raise fail(f"cannot create the output folder {shown}: {path} is a file") from None
        except OSError as err:
            _remove_empty(created)
            raise fail(f"cannot create the output folder {shown}: {_why(err, path)}") from None
        created.append(path)
    return created


def _why(err: OSError, path: Path) -> str:
    reason = err.strerror or str(err)
    return f"{reason} ({path})" if err.filename and Path(err.filename) != path else reason


def _remove_empty(created: list[Path]) -> None:
    """Remove the folders this run created (innermost first) that are still empty."""
    for path in sorted(created, key=lambda p: len(p.parts), reverse=True):
        with contextlib.suppress(OSError):
            path.rmdir()


def _check_target(given: Path, shown: str, folder: Path, kind: Kind, force: bool) -> _Contents:
    """Refuse (exit 2) a target this run may not write into; else what it holds."""
    why = _broken_link(given)
    if why:
        raise fail(f"the output folder {shown} {why}")
    if folder.exists() and not folder.is_dir():
        raise fail(f"the output folder {shown} is a file, not a folder; give a folder with -o")
    if not folder.exists():
        return _Contents()
    try:
        contents = _scan(folder, kind)
    except OSError as err:
        raise fail(f"cannot read the output folder {shown}: {_why(err, folder)}") from None
    other = contents.found_kind
    if other is not None and other != kind:
        raise fail(f"{shown} holds a laminate {other} output, not a {kind}: choose another folder "
                   f"(even --force does not put two kinds of output in one folder)")
    if contents.foreign and not force:
        what = _describe(contents.foreign, folder)
        previous = f"a previous laminate {kind} and " if other == kind else ""
        raise fail(f"{shown} is not empty and holds {previous}files laminate did not write: {what}. "
                   f"Choose a new folder, or add --force to write the {kind} beside them "
                   f"(--force never deletes or overwrites a file laminate did not write)")
    return contents


# File-system conditions a user can fix (space, permissions, read-only media): a clean exit 2.
# Any other OSError while writing is a bug and keeps its traceback.
_USER_FIXABLE = {errno.ENOSPC, errno.EDQUOT, errno.EACCES, errno.EPERM, errno.EROFS, errno.EIO}


def _shown(target: Path, folder: Path) -> str:
    """The target as the user gave it, with the folder it means when that is not obvious."""
    return f"{target} ({folder})" if target.name in ("", ".", "..") else str(target)


@contextlib.contextmanager
def output_folder(target: Path | str, kind: Kind, force: bool = False) -> Iterator[Path]:
    """Yield an empty folder to write a ``kind`` output into; on success its files replace the
    previous output in ``target`` (see the module docstring for what is refused).

    The caller writes ``manifest.json`` into it (:func:`write_manifest`, or the build pipeline's).
    Refusals and file-system errors a user can fix raise the command line's exit 2.
    """
    given = Path(target).expanduser()
    folder = Path(os.path.realpath(given))
    shown = _shown(given, folder)
    contents = _check_target(given, shown, folder, kind, force)
    created = _make_folder(folder, shown)
    for leftover in contents.leftovers:
        shutil.rmtree(leftover, ignore_errors=True)
    try:
        staging = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=folder))
    except OSError as err:
        _remove_empty(created)
        raise fail(f"cannot write into the output folder {shown}: {_why(err, folder)}") from None
    committed = False
    try:
        (staging / STAGING_MARKER).touch()
        out = staging / "output"
        out.mkdir()
        yield out
        _commit(out, staging, folder, shown, kind)
        committed = True
    except OSError as err:
        if err.errno not in _USER_FIXABLE:
            raise
        raise fail(f"cannot write the output into {shown}: {_why(err, folder)}") from None
    finally:
        shutil.rmtree(staging, ignore_errors=True)
        if not committed:
            _remove_empty(created)


def _staged_files(out: Path) -> list[str]:
    """Every file written into the staging folder, the manifest last."""
    files = sorted(p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file() or p.is_symlink())
    if MANIFEST_NAME not in files:
        raise RuntimeError(f"an output folder must carry a {MANIFEST_NAME} naming its kind")
    files.remove(MANIFEST_NAME)
    return files + [MANIFEST_NAME]


def _clashes(new: list[str], folder: Path, ours: set[str]) -> list[str]:
    """The names this run writes that are taken by something that is not a previous output's file."""
    out = []
    for rel in new:
        parts = rel.split("/")
        for i in range(1, len(parts)):
            parent = folder.joinpath(*parts[:i])
            if parent.is_symlink() or (parent.exists() and not parent.is_dir()):
                out.append("/".join(parts[:i]))
        final = folder / rel
        if (final.exists() or final.is_symlink()) and (rel not in ours or final.is_dir()):
            out.append(rel)
    return sorted(set(out))


def _commit(out: Path, staging: Path, folder: Path, shown: str, kind: Kind) -> None:
    """Move the files written into ``out`` into ``folder`` over the previous output of ``kind``."""
    new = _staged_files(out)
    contents = _scan(folder, kind, skip=staging)  # again: the folder may have changed meanwhile
    clashes = _clashes(new, folder, contents.ours)
    if clashes:
        raise fail(f"not written: {shown} already has {_describe(dict.fromkeys(clashes, ''), folder)}, "
                   f"which laminate did not write (or which changed since); move them away first")
    for rel in sorted(contents.ours - set(new)):
        stale = folder / rel
        stale.unlink()
        parent = stale.parent
        while parent != folder and not any(parent.iterdir()):
            parent.rmdir()
            parent = parent.parent
    for rel in new:
        final = folder / rel
        final.parent.mkdir(parents=True, exist_ok=True)
        os.replace(out / rel, final)


def write_manifest(folder: Path, kind: Kind, design: Any, command: str) -> None:
    """Write ``manifest.json`` for a run's output: tool, kind, design and its hash, the command
    (``laminate simulate <design.yaml>``: the file's name, not its path, so the bytes do not
    depend on where it was), every file's sha256. ``design`` is the run's
    :class:`~laminate.design.spec.Design`."""
    from export.manifest import file_hashes
    from laminate import __version__

    document = {
        "generator": f"laminate {__version__}",
        "kind": kind,
        "design": design.name,
        "design_sha256": design.content_hash,
        "command": command,
        "files": file_hashes(folder),
    }
    (folder / MANIFEST_NAME).write_text(json.dumps(document, indent=2, sort_keys=True) + "\n", encoding="utf-8")
