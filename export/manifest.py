"""``manifest.json``: the tool version, the output's kind, the design's content hash, and every
file's sha256 (the command line recognises a previous build by it, see ``laminate.cli.output``)."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from laminate.geometry import Laminate
from laminate.provenance import design_stamp, stamp
from laminate.spec import Design

MANIFEST_NAME = "manifest.json"


def file_hashes(folder: Path) -> dict[str, str]:
    """sha256 of every file under ``folder`` by its relative POSIX path, in sorted order."""
    hashes = {}
    for path in sorted(p for p in folder.rglob("*") if p.is_file()):
        relative = path.relative_to(folder).as_posix()
        if relative != MANIFEST_NAME:
            hashes[relative] = hashlib.sha256(path.read_bytes()).hexdigest()
    return hashes


def write_manifest(laminate: Laminate, out: Path) -> None:
    document = {**stamp(laminate), "kind": "build", "files": file_hashes(out)}
    (out / MANIFEST_NAME).write_text(json.dumps(document, indent=2, sort_keys=True) + "\n", encoding="utf-8")


def write_failure_manifest(design: Design, out: Path) -> None:
    """The manifest of a build whose layout does not fit (``--allow-drc-errors``: the preview only)."""
    document = {**design_stamp(design), "kind": "build", "layout_fits": False, "files": file_hashes(out)}
    (out / MANIFEST_NAME).write_text(json.dumps(document, indent=2, sort_keys=True) + "\n", encoding="utf-8")
