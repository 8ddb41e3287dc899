"""``manifest.json``: the tool version, the output's kind, the design's content hash, and every
file's sha256 (the command line recognises a previous build by it, see ``laminate.app.cli.output``)."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from laminate.design.provenance import stamp
from laminate.design.spec import Design
from laminate.layout.layers.paths import Laminate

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
    document = {**stamp(laminate.design), "kind": "build", "files": file_hashes(out)}
    (out / MANIFEST_NAME).write_text(json.dumps(document, indent=2, sort_keys=True) + "\n", encoding="utf-8")


def write_failure_manifest(design: Design, out: Path) -> None:
    """The manifest of a build whose layout does not fit (``--allow-drc-errors``: the preview only)."""
    document = {**stamp(design), "kind": "build", "layout_fits": False, "files": file_hashes(out)}
    (out / MANIFEST_NAME).write_text(json.dumps(document, indent=2, sort_keys=True) + "\n", encoding="utf-8")
